// The Laplace-Beltrami operator and its smallest eigenpairs (see laplace_beltrami.h).
#include "atlas/mesh/laplace_beltrami.h"

#include "atlas/mesh/cotan_laplacian.h"

#include <Eigen/SparseCholesky>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "atlas/core/error.h"

namespace atlas::mesh {

CotanLaplacian cotan_laplacian(const TriMesh& mesh) {
  const int nv = static_cast<int>(mesh.V.rows()), nf = static_cast<int>(mesh.F.rows());
  ATLAS_REQUIRE(nv > 0 && nf > 0, "cotan_laplacian: empty mesh");
  ATLAS_REQUIRE(mesh.F.minCoeff() >= 0 && mesh.F.maxCoeff() < nv, "cotan_laplacian: a face index is out of range");
  CotanLaplacian L;
  L.mass = Eigen::VectorXd::Zero(nv);
  std::vector<Eigen::Triplet<double>> tri;
  tri.reserve(static_cast<size_t>(nf) * 12);
  for (int f = 0; f < nf; ++f) {
    const int id[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    const Vec3 p[3] = {mesh.V.row(id[0]), mesh.V.row(id[1]), mesh.V.row(id[2])};
    const double a2 = (p[1] - p[0]).cross(p[2] - p[0]).norm();  // twice the area
    for (int k = 0; k < 3; ++k) L.mass[id[k]] += a2 / 6.0;
    if (!(a2 > 0)) continue;  // a degenerate face contributes nothing
    for (int k = 0; k < 3; ++k) {
      // the angle at vertex k faces the edge (k+1, k+2): cot = (u . v) / |u x v|, |u x v| = a2
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      const double w = 0.5 * (p[i] - p[k]).dot(p[j] - p[k]) / a2;
      tri.emplace_back(id[i], id[j], -w);
      tri.emplace_back(id[j], id[i], -w);
      tri.emplace_back(id[i], id[i], w);
      tri.emplace_back(id[j], id[j], w);
    }
  }
  L.stiffness.resize(nv, nv);
  L.stiffness.setFromTriplets(tri.begin(), tri.end());
  L.area = L.mass.sum();
  return L;
}

namespace {

// (S - sigma M)^-1 x for Spectra's generalised shift-invert mode, by a sparse Cholesky
// factorisation (S - sigma M is positive definite for sigma < 0); Spectra's own SymShiftInvert
// uses SparseLU, which is several times slower here.
class CholeskyShiftInvert {
 public:
  using Scalar = double;
  CholeskyShiftInvert(const Eigen::SparseMatrix<double>& S, const Eigen::SparseMatrix<double>& M) : S_(S), M_(M) {}
  Eigen::Index rows() const { return S_.rows(); }
  Eigen::Index cols() const { return S_.cols(); }
  void set_shift(double sigma) {
    llt_.compute(S_ - sigma * M_);
    if (llt_.info() != Eigen::Success)
      throw NumericalError("laplace_spectrum: S - sigma M could not be factorised (a degenerate mesh?)");
  }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<Eigen::VectorXd>(y, rows()) = llt_.solve(Eigen::Map<const Eigen::VectorXd>(x, rows()));
  }

 private:
  const Eigen::SparseMatrix<double>& S_;
  const Eigen::SparseMatrix<double>& M_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> llt_;
};

}  // namespace

LaplaceSpectrum laplace_spectrum(const TriMesh& mesh, int k, double shift) {
  const Eigen::Index nv = mesh.V.rows();
  ATLAS_REQUIRE(k >= 1 && k < nv, "laplace_spectrum: K = " + std::to_string(k) + " must be in [1, #V) for a mesh of " +
                                      std::to_string(nv) + " vertices");
  ATLAS_REQUIRE(shift < 0 && std::isfinite(shift), "laplace_spectrum: the shift must be negative");
  CotanLaplacian L = cotan_laplacian(mesh);
  ATLAS_REQUIRE(L.area > 0, "laplace_spectrum: the mesh has no area");
  LaplaceSpectrum out;
  out.area = L.area;
  out.shift = shift;
  // unit area: S is scale invariant, M scales with the area
  Eigen::SparseMatrix<double> M(nv, nv);
  std::vector<Eigen::Triplet<double>> md;
  md.reserve(static_cast<size_t>(nv));
  for (Eigen::Index v = 0; v < nv; ++v) {
    // a vertex in no face has no mass and an empty row: give it a tiny mass so that the pencil
    // stays definite (its eigenvector is then a spike with a huge eigenvalue, outside the K wanted)
    const double m = L.mass[v] / L.area;
    md.emplace_back(v, v, m > 0 ? m : 1e-12);
  }
  M.setFromTriplets(md.begin(), md.end());
  CholeskyShiftInvert op(L.stiffness, M);
  Spectra::SparseSymMatProd<double> bop(M);
  const Eigen::Index ncv = std::min<Eigen::Index>(nv, 2 * k + 1);
  Spectra::SymGEigsShiftSolver<CholeskyShiftInvert, Spectra::SparseSymMatProd<double>, Spectra::GEigsMode::ShiftInvert> eig(
      op, bop, k, std::max<Eigen::Index>(ncv, k + 1), shift);
  eig.init();
  const int maxit = 1000;
  eig.compute(Spectra::SortRule::LargestMagn, maxit, 1e-10, Spectra::SortRule::SmallestAlge);
  out.iterations = static_cast<int>(eig.num_iterations());
  out.converged = eig.info() == Spectra::CompInfo::Successful;
  out.status = out.converged ? "converged"
               : eig.info() == Spectra::CompInfo::NotConverging
                   ? "not converged after " + std::to_string(maxit) + " restarts"
                   : "failed (numerical issue)";
  if (out.converged) {
    out.values = eig.eigenvalues();
    out.vectors = eig.eigenvectors();
    // ascending (SmallestAlge already sorts so; kept explicit for the HKS and the tests)
    std::vector<int> order(static_cast<size_t>(out.values.size()));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return out.values[a] < out.values[b]; });
    Eigen::VectorXd v(out.values.size());
    Eigen::MatrixXd V(out.vectors.rows(), out.vectors.cols());
    for (size_t i = 0; i < order.size(); ++i) {
      v[static_cast<Eigen::Index>(i)] = out.values[order[i]];
      V.col(static_cast<Eigen::Index>(i)) = out.vectors.col(order[i]);
    }
    out.values = v;
    out.vectors = V;
  }
  return out;
}

}  // namespace atlas::mesh

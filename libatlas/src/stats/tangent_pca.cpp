#include "atlas/stats/tangent_pca.h"

#include <Spectra/MatOp/DenseSymMatProd.h>
#include <Spectra/SymEigsSolver.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <random>

#include "atlas/core/error.h"
#include "atlas/shape_space/tangent_space.h"

namespace atlas::stats {

TangentPca tangent_pca(const shape_space::PreShape& mu, const std::vector<Points>& v, int modes) {
  ATLAS_REQUIRE(!v.empty(), "tangent_pca: no tangent vectors");
  for (const auto& x : v) {
    ATLAS_REQUIRE(x.rows() == mu.surface().rows() && x.cols() == 3, "tangent_pca: a vector does not match the grid");
    if (!x.allFinite()) throw NumericalError("tangent_pca: non-finite tangent vector");
  }
  const int n = static_cast<int>(v.size());
  const double dof = n > 1 ? n - 1.0 : 1.0;
  const Eigen::MatrixXd G = shape_space::gram(mu, v);
  const double total = G.trace() / dof;
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  const int want = modes > 0 ? std::min(modes, n) : n;
  if (n > 400 && want < n / 2) {
    Spectra::DenseSymMatProd<double> op(G);
    Spectra::SymEigsSolver<Spectra::DenseSymMatProd<double>> eig(op, want, std::min(n, 2 * want + 1));
    eig.init();
    eig.compute(Spectra::SortRule::LargestAlge, 1000, 1e-12);
    if (eig.info() != Spectra::CompInfo::Successful) throw NumericalError("tangent_pca: the eigensolver did not converge");
    values = eig.eigenvalues();   // decreasing
    vectors = eig.eigenvectors();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
    if (eig.info() != Eigen::Success) throw NumericalError("tangent_pca: the eigensolver failed");
    values = eig.eigenvalues().reverse();
    vectors = eig.eigenvectors().rowwise().reverse();
  }
  const double largest = values.size() ? std::max(values[0], 0.0) : 0.0;
  int k = 0;
  while (k < values.size() && k < want && values[k] > 1e-12 * largest && values[k] > 0) ++k;
  TangentPca p;
  p.total_variance = total;
  p.variance = values.head(k) / dof;
  p.scores.resize(n, k);
  for (int j = 0; j < k; ++j) {
    // fix the sign: the largest |a_ij| positive (a deterministic orientation of each mode)
    Eigen::Index imax;
    vectors.col(j).cwiseAbs().maxCoeff(&imax);
    if (vectors(imax, j) < 0) vectors.col(j) = -vectors.col(j);
    const double scale = std::sqrt(dof * p.variance[j]);
    Points e = Points::Zero(mu.surface().rows(), 3);
    for (int i = 0; i < n; ++i) e += (vectors(i, j) / scale) * v[i];
    p.modes.push_back(std::move(e));
    p.scores.col(j) = scale * vectors.col(j);
  }
  return p;
}

Points combine_modes(const TangentPca& p, const Eigen::VectorXd& c) {
  ATLAS_REQUIRE(c.size() <= static_cast<Eigen::Index>(p.modes.size()), "combine_modes: more coefficients than modes");
  ATLAS_REQUIRE(!p.modes.empty(), "combine_modes: no modes");
  Points out = Points::Zero(p.modes.front().rows(), 3);
  for (Eigen::Index k = 0; k < c.size(); ++k) out += c[k] * p.modes[static_cast<size_t>(k)];
  return out;
}

std::vector<Points> sample_tangent(const TangentPca& p, int n, std::uint64_t seed) {
  ATLAS_REQUIRE(n >= 0, "sample_tangent: negative count");
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };  // (0, 1)
  auto normal = [&] { return std::sqrt(-2 * std::log(uniform())) * std::cos(2 * std::numbers::pi * uniform()); };
  std::vector<Points> out;
  for (int s = 0; s < n; ++s) {
    Eigen::VectorXd c(p.variance.size());
    for (Eigen::Index k = 0; k < c.size(); ++k) c[k] = normal() * std::sqrt(p.variance[k]);
    out.push_back(combine_modes(p, c));
  }
  return out;
}

}  // namespace atlas::stats

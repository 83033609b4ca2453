#include "atlas/mesh/heat_geodesic.h"

#include <Eigen/SparseCholesky>
#include <cmath>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/mesh/cotan_laplacian.h"
#include "atlas/mesh/laplace_beltrami.h"

namespace atlas::mesh {

struct HeatGeodesic::Impl {
  TriMesh m;
  Eigen::VectorXd mass;                        // lumped (barycentric) vertex areas
  Eigen::SparseMatrix<double> L;               // cotangent stiffness (positive semi-definite)
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> heat, poisson;
  std::vector<Eigen::Matrix3d> grad;           // per face: rows = gradient of each hat function
  std::vector<double> area;

  Eigen::VectorXd solve(const Eigen::VectorXd& u0, const std::vector<std::pair<int, double>>& src) const {
    const Eigen::VectorXd u = heat.solve(u0);
    const int nv = static_cast<int>(m.V.rows());
    Eigen::VectorXd div = Eigen::VectorXd::Zero(nv);
    for (int f = 0; f < m.F.rows(); ++f) {
      const Vec3 uf(u[m.F(f, 0)], u[m.F(f, 1)], u[m.F(f, 2)]);
      Vec3 g = grad[f].transpose() * uf;  // gradient of u in the face
      const double n = g.norm();
      if (!(n > 0)) continue;
      const Vec3 X = -g / n;  // unit field pointing away from the source
      // integrated divergence at each vertex: - area * grad(phi_i) . X  (weak form)
      for (int k = 0; k < 3; ++k) div[m.F(f, k)] -= area[f] * grad[f].row(k).dot(X);
    }
    // L phi = -div in this sign convention (L = integral of grad phi_i . grad phi_j)
    Eigen::VectorXd phi = poisson.solve(-div);
    double at_source = 0;
    for (const auto& [v, w] : src) at_source += w * phi[v];
    phi.array() -= at_source;
    return phi;
  }
};

HeatGeodesic::HeatGeodesic(const TriMesh& mesh, double time_factor) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.m = mesh;
  const int nv = static_cast<int>(mesh.V.rows()), nf = static_cast<int>(mesh.F.rows());
  ATLAS_REQUIRE(nv > 0 && nf > 0, "HeatGeodesic: empty mesh");
  ATLAS_REQUIRE(mesh.F.minCoeff() >= 0 && mesh.F.maxCoeff() < nv, "HeatGeodesic: a face index is out of range");
  I.grad.resize(nf);
  I.area.resize(nf);
  double edge_sum = 0;
  for (int f = 0; f < nf; ++f) {
    const Vec3 p[3] = {mesh.V.row(mesh.F(f, 0)), mesh.V.row(mesh.F(f, 1)), mesh.V.row(mesh.F(f, 2))};
    const Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]);
    const double a2 = n.norm();
    const double a = 0.5 * a2;
    I.area[f] = a;
    edge_sum += (p[1] - p[0]).norm() + (p[2] - p[1]).norm() + (p[0] - p[2]).norm();
    if (!(a > 0)) {
      I.grad[f].setZero();
      continue;
    }
    const Vec3 nh = n / a2;
    for (int k = 0; k < 3; ++k) {
      // gradient of the hat function of vertex k: (n x e_k) / (2a), e_k the opposite edge
      const Vec3 e = p[(k + 2) % 3] - p[(k + 1) % 3];
      I.grad[f].row(k) = (nh.cross(e) / a2).transpose();
    }
  }
  // L_ij = sum over faces of area * grad(phi_i) . grad(phi_j): the cotangent stiffness
  CotanLaplacian cl = cotan_laplacian(mesh);
  I.L = std::move(cl.stiffness);
  I.mass = std::move(cl.mass);
  const double h = edge_sum / (3.0 * nf);
  const double t = time_factor * h * h;
  Eigen::SparseMatrix<double> M(nv, nv);
  std::vector<Eigen::Triplet<double>> md;
  for (int v = 0; v < nv; ++v) md.emplace_back(v, v, I.mass[v]);
  M.setFromTriplets(md.begin(), md.end());
  I.heat.compute(M + t * I.L);
  if (I.heat.info() != Eigen::Success) throw NumericalError("HeatGeodesic: the heat system could not be factorised");
  // L is singular (constants): a tiny mass term makes it definite without changing gradients
  I.poisson.compute(I.L + 1e-10 * M);
  if (I.poisson.info() != Eigen::Success) throw NumericalError("HeatGeodesic: the Poisson system could not be factorised");
}

HeatGeodesic::~HeatGeodesic() = default;
HeatGeodesic::HeatGeodesic(HeatGeodesic&&) noexcept = default;
HeatGeodesic& HeatGeodesic::operator=(HeatGeodesic&&) noexcept = default;

Eigen::VectorXd HeatGeodesic::from_point(int face, const Vec3& bary) const {
  const Impl& I = *impl_;
  ATLAS_REQUIRE(face >= 0 && face < I.m.F.rows(), "HeatGeodesic: face " + std::to_string(face) + " out of range");
  Eigen::VectorXd u0 = Eigen::VectorXd::Zero(I.m.V.rows());
  std::vector<std::pair<int, double>> src;
  for (int k = 0; k < 3; ++k) {
    u0[I.m.F(face, k)] += bary[k];
    src.emplace_back(I.m.F(face, k), bary[k]);
  }
  return I.solve(u0, src);
}

Eigen::VectorXd HeatGeodesic::from_vertex(int vertex) const {
  const Impl& I = *impl_;
  ATLAS_REQUIRE(vertex >= 0 && vertex < I.m.V.rows(), "HeatGeodesic: vertex " + std::to_string(vertex) + " out of range");
  Eigen::VectorXd u0 = Eigen::VectorXd::Zero(I.m.V.rows());
  u0[vertex] = 1.0;
  return I.solve(u0, {{vertex, 1.0}});
}

}  // namespace atlas::mesh

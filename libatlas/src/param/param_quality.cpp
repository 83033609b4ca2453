#include "atlas/param/param_quality.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/mesh/closest_point.h"

namespace atlas::param {

double spherical_triangle_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double num = a.dot(b.cross(c));
  const double den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
  return 2.0 * std::atan2(num, den);
}

DistortionStats area_distortion(const mesh::TriMesh& mesh, const Points& sphere) {
  ATLAS_REQUIRE(sphere.rows() == mesh.V.rows(), "area_distortion: embedding has " + std::to_string(sphere.rows()) +
                                                    " rows for " + std::to_string(mesh.V.rows()) + " vertices");
  DistortionStats s;
  const Eigen::Index nf = mesh.F.rows();
  s.faces = static_cast<int>(nf);
  std::vector<double> A(nf), a(nf);
  double sumA = 0, suma = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vec3 x0 = mesh.V.row(mesh.F(f, 0)), x1 = mesh.V.row(mesh.F(f, 1)), x2 = mesh.V.row(mesh.F(f, 2));
    const Vec3 u0 = sphere.row(mesh.F(f, 0)), u1 = sphere.row(mesh.F(f, 1)), u2 = sphere.row(mesh.F(f, 2));
    A[f] = 0.5 * (x1 - x0).cross(x2 - x0).norm();
    a[f] = spherical_triangle_area(u0, u1, u2);
    if (!(u0.dot(u1.cross(u2)) > 0)) s.flipped++;
    sumA += A[f];
    suma += std::max(0.0, a[f]);
  }
  std::vector<double> logs;
  logs.reserve(nf);
  double wsum = 0, wabs = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (!(A[f] > 0)) continue;
    // a flipped or degenerate spherical face gets the smallest representable ratio
    const double r = std::max(a[f], 1e-300) / suma / (A[f] / sumA);
    const double l = std::log(r);
    logs.push_back(l);
    wsum += A[f];
    wabs += A[f] * std::abs(l);
  }
  if (logs.empty()) return s;
  s.mean_abs_log = wabs / wsum;
  std::sort(logs.begin(), logs.end());
  auto pct = [&](double p) {
    const double x = p * static_cast<double>(logs.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(x));
    const size_t j = std::min(logs.size() - 1, i + 1);
    return logs[i] + (x - static_cast<double>(i)) * (logs[j] - logs[i]);
  };
  s.p5 = pct(0.05);
  s.p50 = pct(0.5);
  s.p95 = pct(0.95);
  s.min_log = logs.front();
  s.max_log = logs.back();
  return s;
}

namespace {
void mean_p95(std::vector<double>& d, double scale, double& mean, double& p95) {
  if (d.empty()) return;
  double s = 0;
  for (double x : d) s += x;
  mean = s / static_cast<double>(d.size()) / scale;
  const size_t k = static_cast<size_t>(0.95 * static_cast<double>(d.size() - 1));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
  p95 = d[k] / scale;
}
}  // namespace

FidelityStats resampling_fidelity(const SphericalMesh& sm, const sphere::Grid& grid) {
  return resampling_fidelity(sm, grid, sm.resample(grid));
}

FidelityStats resampling_fidelity(const SphericalMesh& sm, const sphere::Grid& grid, const Points& samples) {
  const mesh::TriMesh& m = sm.mesh();
  const double diag = mesh::bbox_diagonal(m);
  ATLAS_REQUIRE(diag > 0, "resampling_fidelity: the mesh has zero extent");
  ATLAS_REQUIRE(samples.rows() == grid.size(), "resampling_fidelity: samples do not match the grid");
  Points poles(2, 3);
  poles.row(0) = Eigen::RowVector3d(0, 0, 1);
  poles.row(1) = Eigen::RowVector3d(0, 0, -1);
  const Points pole_values = sm.evaluate(poles);
  mesh::TriMesh gm;
  gm.V.resize(samples.rows() + 2, 3);
  gm.V.topRows(samples.rows()) = samples;
  gm.V.bottomRows(2) = pole_values;
  gm.F = sphere::grid_triangulation(grid);
  FidelityStats r;
  {
    const mesh::ClosestPoint to_mesh(m);
    std::vector<double> d(static_cast<size_t>(samples.rows()));
    for (Eigen::Index i = 0; i < samples.rows(); ++i) d[i] = to_mesh.query(samples.row(i).transpose()).distance;
    mean_p95(d, diag, r.grid_to_mesh_mean, r.grid_to_mesh_p95);
  }
  {
    const mesh::ClosestPoint to_grid(gm);
    std::vector<double> d;
    d.reserve(static_cast<size_t>(m.V.rows() + m.F.rows()));
    for (Eigen::Index v = 0; v < m.V.rows(); ++v) d.push_back(to_grid.query(m.V.row(v).transpose()).distance);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const Vec3 c = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))).transpose() / 3.0;
      d.push_back(to_grid.query(c).distance);
    }
    mean_p95(d, diag, r.mesh_to_grid_mean, r.mesh_to_grid_p95);
  }
  r.mean = std::max(r.grid_to_mesh_mean, r.mesh_to_grid_mean);
  r.p95 = std::max(r.grid_to_mesh_p95, r.mesh_to_grid_p95);
  return r;
}

}  // namespace atlas::param

#pragma once
// A planted registration problem: f2 = O* (f1 o gamma*) for a synthetic creature f1 (closed form),
// with a random smooth landmark-fixing gamma* (the time-1 flow of a random field of the
// landmark-constrained basis, tabulated on a fine grid) and a random rotation O*.
// Shared by the registration tests and the benchmark.
#include <Eigen/Geometry>
#include <random>

#include "atlas/basis/tangent_basis.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/constrained_basis.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/surface_source.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"
#include "atlas/synth/shapes.h"

namespace atlas::test {

// Time-1 flow of the field sum_i c_i b_i (degree L) from the points p (20 midpoint steps).
inline Points flow(const Points& p, const Eigen::VectorXd& c, int L) {
  auto vel = [&](const Points& x) { return basis::tangent_field_at(L, c, x); };
  Points x = p;
  const int steps = 20;
  for (int s = 0; s < steps; ++s) {
    const Points v1 = vel(x);
    Points mid(x.rows(), 3);
    for (int i = 0; i < x.rows(); ++i) mid.row(i) = sphere::exp_map(x.row(i), 0.5 / steps * v1.row(i).transpose());
    const Points v2 = vel(mid);
    for (int i = 0; i < x.rows(); ++i) {
      const Vec3 xi = x.row(i);
      Vec3 vi = v2.row(i).transpose();
      vi -= vi.dot(xi) * xi;
      x.row(i) = sphere::exp_map(xi, vi / steps).normalized();
    }
  }
  return x;
}

struct Planted {
  sphere::Grid grid;
  sphere::Grid fine{144, 288};  // tabulation of gamma* (interpolation error ~5e-5 rad)
  Points landmarks;             // standard positions (coarse-grid nodes near the limb tips)
  Points f1, f2;                // f1 normalised on the grid; f2 = O* (f1 o gamma*) sampled on the grid
  Rotation O_star;
  Eigen::VectorXd field;        // gamma*'s generating field, degree field_degree
  int field_degree = 4;
  Points gamma_fine, gamma_inv_fine;
  synth::SyntheticShape shape;
  Vec3 centroid;
  double scale = 1;

  Points gamma_star(const Points& p) const { return sphere::normalised_rows(sphere::interpolate(fine, gamma_fine, p)); }
  Points gamma_star_inverse(const Points& p) const {
    return sphere::normalised_rows(sphere::interpolate(fine, gamma_inv_fine, p));
  }
  Points f1_at(const Points& p) const {
    Points out(p.rows(), 3);
    for (int i = 0; i < p.rows(); ++i) out.row(i) = (shape.f(p.row(i).transpose()) - centroid).transpose() / scale;
    return out;
  }
  Points f2_at(const Points& p) const { return f1_at(gamma_star(p)) * O_star.transpose(); }
  /// f2 in closed form (no resampling error beyond the fine tabulation of gamma*).
  sphere::FunctionSource exact_source() const {
    return sphere::FunctionSource([this](const Points& s) { return f2_at(s); });
  }
};

inline Planted make_planted(const sphere::Grid& grid, double amplitude, unsigned seed,
                            const synth::CreatureOptions& copts = {}) {
  Planted P;
  P.grid = grid;
  P.shape = synth::creature(copts);
  P.landmarks = sphere::layout_from_positions(grid, P.shape.landmark_params, P.shape.mirror_pairs);
  P.centroid = Vec3::Zero();
  qmap::Normalisation nz;
  P.f1 = qmap::normalise(grid, P.f1_at(grid.points()), &nz);
  P.centroid = nz.centroid;
  P.scale = nz.scale;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd;
  const int M = basis::tangent_basis_size(P.field_degree);
  Eigen::VectorXd c(M);
  for (int i = 0; i < M; ++i) c[i] = nd(rng);
  P.field = registration::constrained_basis(P.field_degree, P.landmarks).projector * c;
  P.field *= amplitude / P.field.norm();
  P.O_star = Eigen::Quaterniond(nd(rng), nd(rng), nd(rng), nd(rng)).normalized().toRotationMatrix();
  P.gamma_fine = flow(P.fine.points(), P.field, P.field_degree);
  P.gamma_inv_fine = flow(P.fine.points(), -P.field, P.field_degree);
  P.f2 = P.f2_at(grid.points());
  return P;
}

}  // namespace atlas::test

#include "atlas/sphere/grid.h"

#include <cmath>
#include <numbers>
#include <string>

#include "atlas/core/error.h"

namespace atlas::sphere {

Grid::Grid(int n_theta, int n_phi) : n_theta_(n_theta), n_phi_(n_phi) {
  ATLAS_REQUIRE(n_theta >= 2 && n_theta <= kMaxNTheta,
                "Grid: n_theta must be 2 to " + std::to_string(kMaxNTheta) + ", got " + std::to_string(n_theta));
  ATLAS_REQUIRE(n_phi >= 4 && n_phi <= kMaxNPhi && n_phi % 2 == 0,
                "Grid: n_phi must be even and 4 to " + std::to_string(kMaxNPhi) + ", got " + std::to_string(n_phi));
  constexpr double pi = std::numbers::pi;
  dtheta_ = pi / n_theta;
  dphi_ = 2.0 * pi / n_phi;
  ring_weights_.resize(n_theta);
  sin_theta_.resize(n_theta);
  for (int i = 0; i < n_theta; ++i) {
    const double t = theta(i);
    // exact band area: dphi * (cos(t - h/2) - cos(t + h/2)) = 2 dphi sin(t) sin(h/2)
    ring_weights_[i] = 2.0 * dphi_ * std::sin(t) * std::sin(0.5 * dtheta_);
    sin_theta_[i] = std::sin(t);
  }
  const int n = size();
  weights_.resize(n);
  points_.resize(n, 3);
  e_theta_.resize(n, 3);
  e_phi_.resize(n, 3);
  for (int i = 0; i < n_theta; ++i) {
    const double t = theta(i), st = std::sin(t), ct = std::cos(t);
    for (int j = 0; j < n_phi; ++j) {
      const double p = phi(j), sp = std::sin(p), cp = std::cos(p);
      const int k = index(i, j);
      weights_[k] = ring_weights_[i];
      points_.row(k) << st * cp, st * sp, ct;
      e_theta_.row(k) << ct * cp, ct * sp, -st;
      e_phi_.row(k) << -sp, cp, 0.0;
    }
  }
  // min_jacobian's reference volumes, the expression it used to evaluate on every call
  triangle_volumes_.resize(2 * n);
  auto volume = [](const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); };
  for (int i = 0; i + 1 < n_theta; ++i)
    for (int j = 0; j < n_phi; ++j) {
      const int jn = next_column(j);
      const int a = index(i, j), b = index(i, jn), c = index(i + 1, j), d = index(i + 1, jn);
      triangle_volumes_[2 * a] = volume(points_.row(a), points_.row(c), points_.row(d));
      triangle_volumes_[2 * a + 1] = volume(points_.row(a), points_.row(d), points_.row(b));
    }
  const int north = 2 * n_phi * (n_theta - 1), south = north + n_phi;
  for (int j = 0; j < n_phi; ++j) {
    const int jn = next_column(j);
    triangle_volumes_[north + j] = volume(Vec3(0, 0, 1), points_.row(index(0, j)), points_.row(index(0, jn)));
    triangle_volumes_[south + j] =
        volume(Vec3(0, 0, -1), points_.row(index(n_theta - 1, jn)), points_.row(index(n_theta - 1, j)));
  }
}

}  // namespace atlas::sphere

namespace atlas::sphere {

Faces grid_triangulation(const Grid& g) {
  const int nt = g.n_theta(), np = g.n_phi(), N = g.size();
  Faces F(2 * np * (nt - 1) + 2 * np, 3);
  int f = 0;
  for (int i = 0; i + 1 < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int a = g.index(i, j), b = g.index(i, (j + 1) % np), c = g.index(i + 1, j), d = g.index(i + 1, (j + 1) % np);
      // (theta, phi) increasing is (south, east): outward orientation is a -> c -> d (south, then east)
      F.row(f++) << a, c, d;
      F.row(f++) << a, d, b;
    }
  for (int j = 0; j < np; ++j) {
    F.row(f++) << N, g.index(0, j), g.index(0, (j + 1) % np);
    F.row(f++) << N + 1, g.index(nt - 1, (j + 1) % np), g.index(nt - 1, j);
  }
  return F;
}

Points grid_mesh_vertices(const Grid& g, const Points& f) {
  ATLAS_REQUIRE(f.rows() == g.size(), "grid_mesh_vertices: surface does not match the grid");
  Points V(g.size() + 2, 3);
  V.topRows(g.size()) = f;
  V.row(g.size()) = f.topRows(g.n_phi()).colwise().mean();
  V.row(g.size() + 1) = f.bottomRows(g.n_phi()).colwise().mean();
  return V;
}

Grid coarse_grid(const Grid& g, int f) {
  if (f > 1 && f % 2 == 1 && g.n_theta() % f == 0 && g.n_phi() % f == 0 && (g.n_phi() / f) % 2 == 0 &&
      g.n_theta() / f >= 4)
    return Grid(g.n_theta() / f, g.n_phi() / f);
  return g;
}

Grid level_grid(const Grid& g, int f) {
  if (f <= 1) return g;
  const Grid nested = coarse_grid(g, f);
  if (nested != g) return nested;
  const int nt = static_cast<int>(std::lround(static_cast<double>(g.n_theta()) / f));
  const int np = 2 * static_cast<int>(std::lround(static_cast<double>(g.n_phi()) / (2.0 * f)));
  if (nt < 4 || np < 4 || (nt >= g.n_theta() && np >= g.n_phi())) return g;
  return Grid(nt, np);
}

bool nests(const Grid& fine, const Grid& coarse) {
  if (fine == coarse) return true;
  const int f = fine.n_theta() / coarse.n_theta();
  return f > 1 && f % 2 == 1 && f * coarse.n_theta() == fine.n_theta() && f * coarse.n_phi() == fine.n_phi();
}

}  // namespace atlas::sphere

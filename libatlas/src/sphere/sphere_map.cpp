#include "atlas/sphere/sphere_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"

namespace atlas::sphere {
namespace {

// Piecewise-linear interpolation of a field (unit map values, or displacement vectors) over the
// triangles of sphere::grid_triangulation(from); the result is not normalised.
Points resample_map_direct(const sphere::Grid& from, const Points& G, const sphere::Grid& to) {
  const int nt = from.n_theta(), np = from.n_phi();
  const Vec3 north = G.topRows(np).colwise().mean();
  const Vec3 south = G.bottomRows(np).colwise().mean();
  Points out(to.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < to.size(); ++k) {
    double theta, phi;
    sphere::to_spherical(to.points().row(k).transpose(), theta, phi);
    const double u = phi / from.dphi();
    int j0 = static_cast<int>(std::floor(u));
    const double b = std::clamp(u - j0, 0.0, 1.0);
    j0 = ((j0 % np) + np) % np;
    const int j1 = (j0 + 1) % np;
    const double t = theta / from.dtheta() - 0.5;
    Vec3 x;
    if (t < 0) {  // north fan: pole, (0, j0), (0, j1)
      const double r = theta / from.theta(0);
      x = (1 - r) * north + r * ((1 - b) * Vec3(G.row(from.index(0, j0))) + b * Vec3(G.row(from.index(0, j1))));
    } else if (t >= nt - 1) {  // south fan
      const double r = (std::numbers::pi - theta) / (std::numbers::pi - from.theta(nt - 1));
      x = (1 - r) * south +
          r * ((1 - b) * Vec3(G.row(from.index(nt - 1, j0))) + b * Vec3(G.row(from.index(nt - 1, j1))));
    } else {
      const int i0 = std::min(static_cast<int>(std::floor(t)), nt - 2);
      const double a = std::clamp(t - i0, 0.0, 1.0);
      const Vec3 A = G.row(from.index(i0, j0)), B = G.row(from.index(i0, j1));
      const Vec3 C = G.row(from.index(i0 + 1, j0)), D = G.row(from.index(i0 + 1, j1));
      // triangles (A, C, D) when a >= b, else (A, D, B): split along the diagonal A-D
      x = a >= b ? Vec3((1 - a) * A + (a - b) * C + b * D) : Vec3((1 - b) * A + (b - a) * B + a * D);
    }
    out.row(k) = x.transpose();
  }
  return out;
}

}  // namespace

Points compose_exp(const Grid& grid, const Points& G, const Points& v, double eps) {
  ATLAS_REQUIRE(G.rows() == grid.size() && v.rows() == grid.size(), "compose_exp: fields do not match the grid");
  Points moved(grid.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < grid.size(); ++k) {
    const Vec3 s = grid.points().row(k);
    moved.row(k) = sphere::exp_map(s, eps * v.row(k).transpose()).transpose();
  }
  Points out = sphere::interpolate(grid, G, moved);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < grid.size(); ++k) out.row(k).normalize();
  return out;
}

// Carry G to another grid through its displacement field d(s) = log_s(G(s)): d is interpolated
// piecewise-linearly (below) and G'(s) = exp_s(d(s) projected on T_s S^2). Exact for the
// identity (and for any map whose displacement is linear on the triangles). Falls back to
// interpolating G itself if that would fold the map.
Points resample_map(const Grid& from, const Points& G, const Grid& to) {
  ATLAS_REQUIRE(G.rows() == from.size(), "resample_map: map does not match its grid");
  if (from == to) return G;
  Points d(from.size(), 3);
  for (int k = 0; k < from.size(); ++k) d.row(k) = sphere::log_map(from.points().row(k), G.row(k)).transpose();
  // interpolate d with the same piecewise-linear scheme; the poles get the ring mean of d
  const Points di = resample_map_direct(from, d, to);
  Points out(to.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < to.size(); ++k) {
    const Vec3 s = to.points().row(k);
    Vec3 v = di.row(k).transpose();
    v -= v.dot(s) * s;
    out.row(k) = sphere::exp_map(s, v).normalized().transpose();
  }
  if (min_jacobian(to, out) > 0) return out;
  Points direct = resample_map_direct(from, G, to);
  for (int k = 0; k < to.size(); ++k) direct.row(k).normalize();
  return direct;
}

double min_jacobian(const Grid& g, const Points& G) {
  ATLAS_REQUIRE(G.rows() == g.size(), "min_jacobian: map does not match the grid");
  const int nt = g.n_theta(), np = g.n_phi(), N = g.size();
  const Vec3 north_img = G.topRows(np).colwise().sum().normalized();
  const Vec3 south_img = G.bottomRows(np).colwise().sum().normalized();
  // mapped volume over the reference one (Grid::triangle_volumes, in this loop's order)
  auto ratio = [](const Vec3& A, const Vec3& B, const Vec3& C, double reference) { return A.dot(B.cross(C)) / reference; };
  const double* vol = g.triangle_volumes().data();
  const double* north_vol = vol + 2 * np * (nt - 1);
  const double* south_vol = north_vol + np;
  // the triangles of sphere::grid_triangulation, ring by ring; min is order-independent, so the
  // parallel reduction is deterministic
  double worst = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) reduction(min : worst)
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int jn = g.next_column(j);
      if (i + 1 < nt) {
        const int a = g.index(i, j), b = g.index(i, jn), c = g.index(i + 1, j), d = g.index(i + 1, jn);
        worst = std::min(worst, ratio(G.row(a), G.row(c), G.row(d), vol[2 * a]));
        worst = std::min(worst, ratio(G.row(a), G.row(d), G.row(b), vol[2 * a + 1]));
      }
      if (i == 0)
        worst = std::min(worst, ratio(north_img, G.row(g.index(0, j)), G.row(g.index(0, jn)), north_vol[j]));
      if (i == nt - 1)
        worst = std::min(worst, ratio(south_img, G.row(g.index(nt - 1, jn)), G.row(g.index(nt - 1, j)), south_vol[j]));
    }
  (void)N;
  return worst;
}

}  // namespace atlas::sphere

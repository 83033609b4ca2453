#include "atlas/registration/landmark_warp.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::registration {

Points landmark_warp(const Points& points, const Points& from, const Points& to, const WarpOptions& o) {
  const Eigen::Index n = from.rows();
  ATLAS_REQUIRE(to.rows() == n, "landmark_warp: 'from' and 'to' differ in count");
  ATLAS_REQUIRE(o.steps >= 1, "landmark_warp: steps must be >= 1");
  if (n == 0) return points;
  double dmin = std::numeric_limits<double>::infinity();
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = a + 1; b < n; ++b) {
      dmin = std::min(dmin, (from.row(a) - from.row(b)).norm());
      dmin = std::min(dmin, (to.row(a) - to.row(b)).norm());
    }
  ATLAS_REQUIRE(dmin > 1e-6, "landmark_warp: two landmarks coincide");
  const double sigma = o.sigma > 0 ? o.sigma : std::clamp(0.5 * dmin, 0.15, 0.6);
  auto kernel = [sigma](const Vec3& a, const Vec3& b) { return std::exp(-(a - b).squaredNorm() / (2 * sigma * sigma)); };
  // exact matches of 'from' among the points, so they can be set exactly at the end
  std::vector<std::pair<Eigen::Index, Eigen::Index>> exact;
  for (Eigen::Index p = 0; p < points.rows(); ++p)
    for (Eigen::Index k = 0; k < n; ++k)
      if ((points.row(p) - from.row(k)).squaredNorm() < 1e-24) exact.emplace_back(p, k);
  Points X = points;
  Points x = from;  // landmark trackers
  for (int step = 0; step < o.steps; ++step) {
    const int remaining = o.steps - step;
    Points alpha(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) alpha.row(k) = sphere::log_map(x.row(k), to.row(k)) / remaining;
    Eigen::MatrixXd K(n, n);
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = 0; b < n; ++b) K(a, b) = kernel(x.row(a), x.row(b));
    const Eigen::LLT<Eigen::MatrixXd> llt(K);
    if (llt.info() != Eigen::Success) throw NumericalError("landmark_warp: kernel system is singular");
    const Eigen::MatrixXd beta = llt.solve(Eigen::MatrixXd(alpha));
#pragma omp parallel for schedule(static)
    for (Eigen::Index p = 0; p < X.rows(); ++p) {
      const Vec3 s = X.row(p);
      Vec3 v = Vec3::Zero();
      for (Eigen::Index k = 0; k < n; ++k) v += kernel(s, x.row(k)) * beta.row(k).transpose();
      v -= v.dot(s) * s;
      X.row(p) = sphere::exp_map(s, v).normalized();
    }
    for (Eigen::Index k = 0; k < n; ++k) x.row(k) = sphere::exp_map(x.row(k), alpha.row(k)).normalized();
  }
  for (auto [p, k] : exact) X.row(p) = to.row(k);
  return X;
}

double min_jacobian(const sphere::Grid& g, const Points& G) {
  ATLAS_REQUIRE(G.rows() == g.size(), "min_jacobian: map does not match the grid");
  const int nt = g.n_theta(), np = g.n_phi(), N = g.size();
  const Vec3 north_img = G.topRows(np).colwise().sum().normalized();
  const Vec3 south_img = G.bottomRows(np).colwise().sum().normalized();
  auto ratio = [&](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& A, const Vec3& B, const Vec3& C) {
    return A.dot(B.cross(C)) / a.dot(b.cross(c));
  };
  const Points& S = g.points();
  // the triangles of sphere::grid_triangulation, ring by ring; min is order-independent, so the
  // parallel reduction is deterministic
  double worst = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) reduction(min : worst)
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int jn = (j + 1) % np;
      if (i + 1 < nt) {
        const int a = g.index(i, j), b = g.index(i, jn), c = g.index(i + 1, j), d = g.index(i + 1, jn);
        worst = std::min(worst, ratio(S.row(a), S.row(c), S.row(d), G.row(a), G.row(c), G.row(d)));
        worst = std::min(worst, ratio(S.row(a), S.row(d), S.row(b), G.row(a), G.row(d), G.row(b)));
      }
      if (i == 0)
        worst = std::min(worst, ratio(Vec3(0, 0, 1), S.row(g.index(0, j)), S.row(g.index(0, jn)), north_img,
                                      G.row(g.index(0, j)), G.row(g.index(0, jn))));
      if (i == nt - 1)
        worst = std::min(worst, ratio(Vec3(0, 0, -1), S.row(g.index(nt - 1, jn)), S.row(g.index(nt - 1, j)), south_img,
                                      G.row(g.index(nt - 1, jn)), G.row(g.index(nt - 1, j))));
    }
  (void)N;
  return worst;
}

WarpResult warp_grid_map(const sphere::Grid& grid, const Points& from, const Points& to, const WarpOptions& o) {
  WarpOptions opts = o;
  for (int attempt = 0; attempt < 4; ++attempt) {
    WarpResult r;
    r.points = landmark_warp(grid.points(), from, to, opts);
    r.steps = opts.steps;
    r.min_jacobian = min_jacobian(grid, r.points);
    if (r.min_jacobian > 0 || attempt == 3) return r;
    opts.steps *= 2;
  }
  return {};
}

}  // namespace atlas::registration

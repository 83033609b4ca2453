#include "atlas/sphere/landmark_warp.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/sphere/s2.h"
#include "atlas/sphere/sphere_map.h"

namespace atlas::sphere {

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

WarpResult warp_grid_map(const sphere::Grid& grid, const Points& from, const Points& to, const WarpOptions& o) {
  const ThreadBudget budget;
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

}  // namespace atlas::sphere

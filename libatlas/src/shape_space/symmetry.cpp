#include "atlas/shape_space/symmetry.h"

#include <algorithm>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/landmark_layout.h"

namespace atlas::shape_space {

Eigen::Matrix3d reflection() { return Eigen::Vector3d(1, -1, 1).asDiagonal(); }

std::vector<int> mirror_permutation(int n, const MirrorPairs& pairs) {
  std::vector<int> pi(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) pi[static_cast<size_t>(k)] = k;
  std::vector<char> used(static_cast<size_t>(n), 0);
  for (auto [a, b] : pairs) {
    ATLAS_REQUIRE(a >= 0 && b >= 0 && a < n && b < n,
                  "mirror pair (" + std::to_string(a) + ", " + std::to_string(b) + ") is out of range for " +
                      std::to_string(n) + " landmarks");
    ATLAS_REQUIRE(a != b, "mirror pair (" + std::to_string(a) + ", " + std::to_string(b) + ") names one landmark twice");
    ATLAS_REQUIRE(!used[static_cast<size_t>(a)] && !used[static_cast<size_t>(b)],
                  "mirror pair (" + std::to_string(a) + ", " + std::to_string(b) + "): a landmark is in two pairs");
    used[static_cast<size_t>(a)] = used[static_cast<size_t>(b)] = 1;
    pi[static_cast<size_t>(a)] = b;
    pi[static_cast<size_t>(b)] = a;
  }
  return pi;
}

bool is_mirror_symmetric(const Points& standard, const MirrorPairs& pairs) {
  const int n = static_cast<int>(standard.rows());
  const std::vector<int> pi = mirror_permutation(n, pairs);
  constexpr double kNodeTolerance = 1e-9;  // as sphere::node_indices
  for (int j = 0; j < n; ++j) {
    const Vec3 m = sphere::mirror(Vec3(standard.row(pi[static_cast<size_t>(j)]).transpose()));
    if ((m - standard.row(j).transpose()).norm() > kNodeTolerance) return false;
  }
  return true;
}

PreShape mirror_image(const PreShape& f, const MirrorPairs& pairs, bool* resampled) {
  const sphere::Grid& grid = f.grid();
  const Points& s = f.landmarks();
  const int n = static_cast<int>(s.rows());
  const std::vector<int> pi = mirror_permutation(n, pairs);
  const Eigen::Matrix3d R = reflection();
  // g = R f o sigma on the grid: sigma maps node (i, j) to node (i, (n_phi - j) mod n_phi)
  const Points& F = f.surface();
  Points g(F.rows(), 3);
  const int np = grid.n_phi();
  for (int i = 0; i < grid.n_theta(); ++i)
    for (int j = 0; j < np; ++j)
      g.row(grid.index(i, j)) = (R * F.row(grid.index(i, (np - j) % np)).transpose()).transpose();
  const bool symmetric = is_mirror_symmetric(s, pairs);
  if (resampled) *resampled = !symmetric;
  if (symmetric) return PreShape::normalised(f.shared_grid(), g, s);  // normalised only against round-off
  // landmark j of g is at sigma(s_pi(j)): warp it onto s_j
  Points dirs(n, 3);
  for (int j = 0; j < n; ++j) dirs.row(j) = sphere::mirror(Vec3(s.row(pi[static_cast<size_t>(j)]).transpose())).transpose();
  return warp_to_layout(f.shared_grid(), g, dirs, s);
}

PreShape path_midpoint(std::shared_ptr<const sphere::Grid> grid, const geodesic::PathResult& path, const Points& landmarks) {
  ATLAS_REQUIRE(!path.path.empty(), "path_midpoint: empty path");
  const size_t T = path.path.size() - 1;
  if (T == 0) return PreShape::normalised(std::move(grid), path.path[0], landmarks);
  // the arc-length midpoint: the straightened path is not exactly constant-speed, so F_{T/2} may
  // lie off the middle; interpolate linearly within the segment that holds half the length
  std::vector<double> seg(T);
  double total = 0;
  for (size_t k = 0; k < T; ++k) {
    double e = 0, l = 0;
    geodesic::path_energy(*grid, {path.path[k], path.path[k + 1]}, e, l);
    seg[k] = l;
    total += l;
  }
  double run = 0;
  for (size_t k = 0; k < T; ++k) {
    if (run + seg[k] >= total / 2 || k + 1 == T) {
      const double t = seg[k] > 0 ? std::clamp((total / 2 - run) / seg[k], 0.0, 1.0) : 0.0;
      return PreShape::normalised(std::move(grid), Points((1 - t) * path.path[k] + t * path.path[k + 1]), landmarks);
    }
    run += seg[k];
  }
  return PreShape::normalised(std::move(grid), path.path[T / 2], landmarks);
}

SymmetryResult symmetry_score(const PreShape& f, const MirrorPairs& pairs, const SymmetryOptions& opts) {
  SymmetryResult r;
  const PreShape g = mirror_image(f, pairs, &r.resampled);
  DistanceOptions o = opts.distance;
  o.landmarks = f.landmarks();
  r.distance = shape_distance(f.grid(), f.surface(), g.surface(), o);
  r.asymmetry = r.distance.distance;
  r.chord = r.distance.path.chord;
  r.mirror = g.surface();
  r.symmetrised = path_midpoint(f.shared_grid(), r.distance.path, f.landmarks()).surface();
  return r;
}

}  // namespace atlas::shape_space

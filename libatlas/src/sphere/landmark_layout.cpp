#include "atlas/sphere/landmark_layout.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::sphere {

Vec3 mirror(const Vec3& s) { return Vec3(s.x(), -s.y(), s.z()); }

namespace {

struct Candidates {
  Points pts;
  std::vector<char> on_plane;   // y == 0 (phi = 0 or pi)
  std::vector<char> upper;      // y > 0
};

Candidates candidates(const sphere::Grid& grid, const LayoutOptions& o) {
  const sphere::Grid c = coarse_grid(grid, o.coarse_factor);
  const double tmin = o.min_pole_distance_deg * std::numbers::pi / 180.0;
  std::vector<Vec3> v;
  Candidates out;
  for (int i = 0; i < c.n_theta(); ++i) {
    if (c.theta(i) < tmin || c.theta(i) > std::numbers::pi - tmin) continue;
    for (int j = 0; j < c.n_phi(); ++j) {
      const Vec3 p = c.points().row(c.index(i, j));
      v.push_back(p);
      out.on_plane.push_back(j == 0 || 2 * j == c.n_phi());
      out.upper.push_back(j > 0 && 2 * j < c.n_phi());
    }
  }
  out.pts.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t k = 0; k < v.size(); ++k) out.pts.row(k) = v[k];
  return out;
}

std::vector<int> partner_of(int n, const std::vector<std::pair<int, int>>& pairs) {
  std::vector<int> partner(n, -1);
  for (auto [a, b] : pairs) {
    ATLAS_REQUIRE(a >= 0 && a < n && b >= 0 && b < n && a != b, "landmark layout: invalid mirror pair");
    ATLAS_REQUIRE(partner[a] < 0 && partner[b] < 0, "landmark layout: a landmark is in two mirror pairs");
    partner[a] = b;
    partner[b] = a;
  }
  return partner;
}

}  // namespace

Points standard_layout(const sphere::Grid& grid, int n, const std::vector<std::pair<int, int>>& pairs,
                       const LayoutOptions& o) {
  ATLAS_REQUIRE(n >= 1, "standard_layout: need at least one landmark");
  const std::vector<int> partner = partner_of(n, pairs);
  const Candidates c = candidates(grid, o);
  Points out(n, 3);
  std::vector<Vec3> chosen;
  std::vector<char> done(n, 0);
  for (int k = 0; k < n; ++k) {
    if (done[k]) continue;
    const bool paired = partner[k] >= 0;
    double best = -1;
    int best_i = -1;
    for (int i = 0; i < c.pts.rows(); ++i) {
      if (paired ? !c.upper[i] : !c.on_plane[i]) continue;
      const Vec3 p = c.pts.row(i);
      double d = chosen.empty() ? 1.0 - std::abs(p.z()) : 1e9;  // first: nearest the equator
      for (const Vec3& q : chosen) d = std::min(d, sphere::angle_between(p, q));
      if (paired) {
        d = std::min(d, sphere::angle_between(p, mirror(p)));
        for (const Vec3& q : chosen) d = std::min(d, sphere::angle_between(mirror(p), q));
      }
      if (d > best + 1e-12) {
        best = d;
        best_i = i;
      }
    }
    if (best_i < 0) throw InvalidArgument("standard_layout: no room for " + std::to_string(n) + " landmarks");
    const Vec3 p = c.pts.row(best_i);
    out.row(k) = p;
    chosen.push_back(p);
    done[k] = 1;
    if (paired) {
      out.row(partner[k]) = mirror(p);
      chosen.push_back(mirror(p));
      done[partner[k]] = 1;
    }
  }
  return out;
}

Points layout_from_positions(const sphere::Grid& grid, const Points& pos, const std::vector<std::pair<int, int>>& pairs,
                             const LayoutOptions& o) {
  const int n = static_cast<int>(pos.rows());
  const std::vector<int> partner = partner_of(n, pairs);
  const sphere::Grid c = coarse_grid(grid, o.coarse_factor);
  const double tmin = o.min_pole_distance_deg * std::numbers::pi / 180.0;
  Points out(n, 3);
  auto snap = [&](Vec3 p, bool plane, bool upper) {
    double theta, phi;
    sphere::to_spherical(p, theta, phi);
    theta = std::clamp(theta, tmin, std::numbers::pi - tmin);
    int i = static_cast<int>(std::lround(theta / c.dtheta() - 0.5));
    i = std::clamp(i, 0, c.n_theta() - 1);
    while (c.theta(i) < tmin && i + 1 < c.n_theta()) ++i;
    while (c.theta(i) > std::numbers::pi - tmin && i > 0) --i;
    int j = static_cast<int>(std::lround(phi / c.dphi())) % c.n_phi();
    if (plane) j = (j > c.n_phi() / 4 && j < 3 * c.n_phi() / 4) ? c.n_phi() / 2 : 0;
    if (upper) j = std::clamp(j, 1, c.n_phi() / 2 - 1);
    return Vec3(c.points().row(c.index(i, j)));
  };
  const bool symmetric = !pairs.empty();
  for (int k = 0; k < n; ++k) {
    const Vec3 p = pos.row(k).normalized();
    if (!symmetric) {
      out.row(k) = snap(p, false, false);
    } else if (partner[k] < 0) {
      out.row(k) = snap(p, true, false);
    } else if (partner[k] > k) {
      Vec3 a = p, b = mirror(Vec3(pos.row(partner[k]).normalized()));
      Vec3 m = (a + b).normalized();
      if (m.y() < 0) m = mirror(m);  // the first of the pair on the y > 0 side
      const Vec3 s = snap(m, false, true);
      out.row(k) = s;
      out.row(partner[k]) = mirror(s);
    }
  }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if ((out.row(a) - out.row(b)).norm() < 1e-9)
        throw InvalidArgument("layout_from_positions: landmarks " + std::to_string(a) + " and " + std::to_string(b) +
                              " fall on the same grid node");
  return out;
}

std::vector<int> node_indices(const sphere::Grid& grid, const Points& pos) {
  std::vector<int> out;
  for (Eigen::Index k = 0; k < pos.rows(); ++k) {
    double theta, phi;
    sphere::to_spherical(pos.row(k).transpose(), theta, phi);
    const int i = std::clamp(static_cast<int>(std::lround(theta / grid.dtheta() - 0.5)), 0, grid.n_theta() - 1);
    const int j = static_cast<int>(std::lround(phi / grid.dphi())) % grid.n_phi();
    const int node = grid.index(i, j);
    if ((grid.points().row(node) - pos.row(k)).norm() > 1e-9)
      throw InvalidArgument("landmark " + std::to_string(k) + " is not at a grid node (standard positions must be nodes)");
    out.push_back(node);
  }
  return out;
}

std::vector<Rotation> icosahedral_rotations() {
  const double phi = (1 + std::sqrt(5.0)) / 2;
  const Rotation a = Eigen::AngleAxisd(2 * std::numbers::pi / 5, Vec3(0, 1, phi).normalized()).toRotationMatrix();
  Rotation b;
  b << 0, 0, 1, 1, 0, 0, 0, 1, 0;  // cyclic permutation of the axes: 120 degrees about (1, 1, 1)
  std::vector<Rotation> g = {Rotation::Identity()};
  for (size_t k = 0; k < g.size() && g.size() < 61; ++k)
    for (const Rotation& gen : {a, b}) {
      const Rotation r = gen * g[k];
      bool found = false;
      for (const Rotation& q : g)
        if ((q - r).cwiseAbs().maxCoeff() < 1e-9) found = true;
      if (!found) g.push_back(r);
    }
  return g;
}

std::vector<int> mirror_permutation(int n, const std::vector<std::pair<int, int>>& pairs) {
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

bool is_mirror_symmetric(const Points& standard, const std::vector<std::pair<int, int>>& pairs) {
  const int n = static_cast<int>(standard.rows());
  const std::vector<int> pi = mirror_permutation(n, pairs);
  constexpr double kNodeTolerance = 1e-9;  // as node_indices
  for (int j = 0; j < n; ++j) {
    const Vec3 m = mirror(Vec3(standard.row(pi[static_cast<size_t>(j)]).transpose()));
    if ((m - standard.row(j).transpose()).norm() > kNodeTolerance) return false;
  }
  return true;
}

}  // namespace atlas::sphere

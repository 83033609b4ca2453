#include "atlas/sphere/landmark_flow.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::sphere {
namespace {

// An arc from p to q: the axis and angle of the turn, or false when p and q are (nearly) antipodal
// or equal.
bool arc(const Vec3& p, const Vec3& q, Vec3& axis, double& angle) {
  angle = angle_between(p, q);
  const Vec3 w = p.cross(q);
  if (!(angle > 1e-15) || !(angle < std::numbers::pi - 1e-3) || !(w.norm() > 1e-15)) return false;
  axis = w.normalized();
  return true;
}

// Smallest chord distance from the arc p -> q (about axis, by angle) to o.
double arc_distance(const Vec3& p, const Vec3& axis, double angle, const Vec3& o) {
  const Vec3 e2 = axis.cross(p);
  const double t = std::atan2(o.dot(e2), o.dot(p));
  double best = std::min((p - o).norm(), (rotate_about(p, axis, angle) - o).norm());
  if (t > 0 && t < angle) best = std::min(best, (std::cos(t) * p + std::sin(t) * e2 - o).norm());
  return best;
}

// Clearance of the arc p -> q from the rows of `pts` other than `skip`; -1 if there is no arc.
double arc_clearance(const Vec3& p, const Vec3& q, const Points& pts, Eigen::Index skip) {
  Vec3 axis;
  double angle;
  if (!arc(p, q, axis, angle)) return -1;
  double c = std::numeric_limits<double>::infinity();
  for (Eigen::Index b = 0; b < pts.rows(); ++b)
    if (b != skip) c = std::min(c, arc_distance(p, axis, angle, pts.row(b).transpose()));
  return c;
}

Points fibonacci_sphere(int m) {
  Points w(m, 3);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < m; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / m, r = std::sqrt(std::max(0.0, 1 - z * z));
    w.row(i) << r * std::cos(golden * i), r * std::sin(golden * i), z;
  }
  return w;
}

double min_separation(const Points& p, Eigen::Index& ia, Eigen::Index& ib) {
  double d = std::numeric_limits<double>::infinity();
  for (Eigen::Index a = 0; a < p.rows(); ++a)
    for (Eigen::Index b = a + 1; b < p.rows(); ++b)
      if ((p.row(a) - p.row(b)).norm() < d) {
        d = (p.row(a) - p.row(b)).norm();
        ia = a;
        ib = b;
      }
  return d;
}

}  // namespace

double flow_profile(double s) {
  if (!(s < 1)) return 0.0;
  const double u = 1 - s;
  return u * u * u * u * (4 * s + 1);
}

Vec3 flow_velocity(const Vec3& x, const Vec3& centre, const Vec3& axis, double radius) {
  return flow_profile((x - centre).norm() / radius) * axis.cross(x);
}

// max |psi'(s)| = 20 s (1 - s)^3 at s = 1/4
double max_flow_step(double radius) { return radius / (2 * 2.109375); }

Vec3 flow_step(const Vec3& x, const Vec3& centre, const Vec3& axis, double h, double radius) {
  const double w = flow_profile((x - centre).norm() / radius);
  return w > 0 ? Vec3(rotate_about(x, axis, h * w).normalized()) : x;
}

Vec3 rotate_about(const Vec3& x, const Vec3& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return c * x + s * axis.cross(x) + (1 - c) * axis.dot(x) * axis;
}

std::vector<FlowLeg> plan_landmark_flow(const Points& from, const Points& to, const FlowOptions& o) {
  const Eigen::Index n = from.rows();
  ATLAS_REQUIRE(from.cols() == 3 && to.cols() == 3 && to.rows() == n,
                "landmark flow: 'from' and 'to' must both be n x 3 (" + std::to_string(from.rows()) + " and " +
                    std::to_string(to.rows()) + " rows)");
  ATLAS_REQUIRE(o.max_radius > 0 && o.step_fraction > 0 && o.waypoints >= 12, "landmark flow: bad options");
  for (Eigen::Index k = 0; k < n; ++k)
    ATLAS_REQUIRE(std::abs(from.row(k).norm() - 1) < 1e-9 && std::abs(to.row(k).norm() - 1) < 1e-9,
                  "landmark flow: landmark positions must be unit vectors");
  Eigen::Index a = 0, b = 0;
  if (min_separation(from, a, b) < 1e-9)
    throw InvalidArgument("landmark flow: landmarks " + std::to_string(a + 1) + " and " + std::to_string(b + 1) +
                          " coincide (no map of the sphere can send one point to two)");
  if (min_separation(to, a, b) < 1e-9)
    throw InvalidArgument("landmark flow: the targets of landmarks " + std::to_string(a + 1) + " and " +
                          std::to_string(b + 1) + " coincide (a one-to-one map cannot send two points to one)");
  // a clearance that is good enough to go straight: half the smallest separation of the starts
  // and of the targets (capped by the largest support radius)
  double sep = std::numeric_limits<double>::infinity();
  sep = std::min(sep, min_separation(from, a, b));
  sep = std::min(sep, min_separation(to, a, b));
  const double good = std::min(o.max_radius, 0.5 * sep);
  const Points W = fibonacci_sphere(o.waypoints);
  Points cur = from;
  std::vector<char> done(static_cast<size_t>(n), 0);
  std::vector<FlowLeg> legs;
  auto emit = [&](Eigen::Index k, const Vec3& q, double clearance, bool final) {
    FlowLeg l;
    l.landmark = static_cast<int>(k);
    l.from = cur.row(k).transpose();
    l.to = q;
    arc(l.from, l.to, l.axis, l.angle);
    l.radius = std::min(o.max_radius, clearance);
    legs.push_back(l);
    cur.row(k) = q.transpose();
    if (final) done[static_cast<size_t>(k)] = 1;
  };
  for (Eigen::Index k = 0; k < n; ++k)
    if ((cur.row(k) - to.row(k)).norm() < 1e-15) {
      cur.row(k) = to.row(k);
      done[static_cast<size_t>(k)] = 1;
    }
  for (int iter = 0; iter < 6 * n + 6; ++iter) {
    if (std::all_of(done.begin(), done.end(), [](char d) { return d != 0; })) return legs;
    // the best straight leg onto a target
    double best = -1;
    Eigen::Index bk = -1;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (done[static_cast<size_t>(k)]) continue;
      const double c = arc_clearance(cur.row(k).transpose(), to.row(k).transpose(), cur, k);
      if (c > best) {
        best = c;
        bk = k;
      }
    }
    if (best >= good) {
      emit(bk, to.row(bk).transpose(), best, true);
      continue;
    }
    // the best path through one waypoint
    double best2 = -1;
    Eigen::Index bk2 = -1, bw = -1;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (done[static_cast<size_t>(k)]) continue;
      for (Eigen::Index w = 0; w < W.rows(); ++w) {
        const double c1 = arc_clearance(cur.row(k).transpose(), W.row(w).transpose(), cur, k);
        if (!(c1 > best2)) continue;
        const double c = std::min(c1, arc_clearance(W.row(w).transpose(), to.row(k).transpose(), cur, k));
        if (c > best2) {
          best2 = c;
          bk2 = k;
          bw = w;
        }
      }
    }
    if (best2 > 1.5 * best && best2 > 1e-6) {
      const Vec3 wp = W.row(bw).transpose();
      emit(bk2, wp, best2, false);
      emit(bk2, to.row(bk2).transpose(), best2, true);
      continue;
    }
    if (best > 1e-6) {
      emit(bk, to.row(bk).transpose(), best, true);
      continue;
    }
    // every remaining target is held by another landmark (a permutation): move one landmark to
    // a free waypoint, away from the others and from every target
    double best3 = -1;
    Eigen::Index bk3 = -1, bw3 = -1;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (done[static_cast<size_t>(k)]) continue;
      for (Eigen::Index w = 0; w < W.rows(); ++w) {
        double c = arc_clearance(cur.row(k).transpose(), W.row(w).transpose(), cur, k);
        for (Eigen::Index j = 0; j < n; ++j) c = std::min(c, (to.row(j) - W.row(w)).norm());
        if (c > best3) {
          best3 = c;
          bk3 = k;
          bw3 = w;
        }
      }
    }
    if (!(best3 > 1e-6)) break;
    emit(bk3, W.row(bw3).transpose(), best3, false);
  }
  throw NumericalError("landmark flow: no collision-free path found for the landmarks (does not happen for distinct points)");
}

Points landmark_flow(const Points& points, const Points& from, const Points& to, const FlowOptions& o) {
  const auto legs = plan_landmark_flow(from, to, o);
  std::vector<std::pair<Eigen::Index, Eigen::Index>> exact;
  for (Eigen::Index p = 0; p < points.rows(); ++p)
    for (Eigen::Index k = 0; k < from.rows(); ++k)
      if ((points.row(p) - from.row(k)).squaredNorm() < 1e-24) exact.emplace_back(p, k);
  Points X = points;
  for (const FlowLeg& l : legs) {
    const double h = std::min(1.0, o.step_fraction) * max_flow_step(l.radius);
    const int steps = std::max(1, static_cast<int>(std::ceil(l.angle / h)));
    const double dt = l.angle / steps;
    for (int s = 0; s < steps; ++s) {
      const Vec3 c = rotate_about(l.from, l.axis, s * dt);
      for (Eigen::Index p = 0; p < X.rows(); ++p) X.row(p) = flow_step(X.row(p).transpose(), c, l.axis, dt, l.radius).transpose();
    }
  }
  for (auto [p, k] : exact) X.row(p) = to.row(k);
  return X;
}

}  // namespace atlas::sphere

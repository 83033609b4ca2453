#include "atlas/sphere/s2.h"

#include <cmath>
#include <numbers>

namespace atlas::sphere {

Vec3 from_spherical(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

void to_spherical(const Vec3& p, double& theta, double& phi) {
  theta = std::atan2(std::sqrt(p.x() * p.x() + p.y() * p.y()), p.z());  // not hypot: no overflow to guard against, and it is slow
  phi = std::atan2(p.y(), p.x());
  if (phi < 0) phi += 2.0 * std::numbers::pi;
  if (phi >= 2.0 * std::numbers::pi) phi = 0.0;
}

double angle_between(const Vec3& p, const Vec3& q) { return std::atan2(p.cross(q).norm(), p.dot(q)); }

Vec3 exp_map(const Vec3& p, const Vec3& v) {
  const double n2 = v.squaredNorm();
  if (n2 < 1.0 / 16) {
    // n = |v| < 1/4 (every step of a registration or a flow): the Taylor series of cos n and
    // sin(n) / n to n^12, in Horner form; the first omitted terms, n^14 / 14! and n^14 / 15!, are
    // below 1e-19 there, far under round-off. Cheaper than sincos, and no division by n.
    const double c =
        1 + n2 * (-1.0 / 2 + n2 * (1.0 / 24 + n2 * (-1.0 / 720 + n2 * (1.0 / 40320 + n2 * (-1.0 / 3628800 + n2 * (1.0 / 479001600))))));
    const double sn =
        1 + n2 * (-1.0 / 6 + n2 * (1.0 / 120 + n2 * (-1.0 / 5040 + n2 * (1.0 / 362880 + n2 * (-1.0 / 39916800 + n2 * (1.0 / 6227020800))))));
    return c * p + sn * v;
  }
  const double n = std::sqrt(n2);
  return std::cos(n) * p + std::sin(n) * (v / n);
}

Vec3 log_map(const Vec3& p, const Vec3& q) {
  const Vec3 w = q - p.dot(q) * p;  // component of q tangent at p
  const double wn = w.norm();
  const double a = angle_between(p, q);
  if (wn < 1e-300) {
    if (a < 1.0) return Vec3::Zero();
    Vec3 t1, t2;
    tangent_frame(p, t1, t2);
    return std::numbers::pi * t1;
  }
  return a * (w / wn);
}

void tangent_frame(const Vec3& p, Vec3& t1, Vec3& t2) {
  // pick the coordinate axis least aligned with p
  Vec3 a = std::abs(p.x()) < 0.6 ? Vec3::UnitX() : (std::abs(p.y()) < 0.6 ? Vec3::UnitY() : Vec3::UnitZ());
  t1 = (a - a.dot(p) * p).normalized();
  t2 = p.cross(t1);
}

Points normalised_rows(const Points& p) {
  Points out(p.rows(), 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) out.row(i) = p.row(i).normalized();
  return out;
}

}  // namespace atlas::sphere

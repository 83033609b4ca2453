// Geometry of S^2: exp/log maps, angles, frames.
#include <cmath>
#include <numbers>
#include <random>

#include "atlas/sphere/s2.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::sphere;

// exp/log are closed-form; round-off of a few ulps times pi.
constexpr double kTol = 1e-12;

TEST_CASE("exp and log maps are inverse and length-preserving", "[sphere]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 200; ++t) {
    const Vec3 p = Vec3(nd(rng), nd(rng), nd(rng)).normalized();
    const Vec3 q = Vec3(nd(rng), nd(rng), nd(rng)).normalized();
    const Vec3 v = log_map(p, q);
    CHECK(std::abs(v.dot(p)) < kTol);
    CHECK(std::abs(v.norm() - angle_between(p, q)) < kTol);
    CHECK((exp_map(p, v) - q).norm() < kTol);
    CHECK(std::abs(exp_map(p, v).norm() - 1) < kTol);
  }
  const Vec3 p(0, 0, 1);
  CHECK((exp_map(p, Vec3::Zero()) - p).norm() == 0.0);
  CHECK(log_map(p, p).norm() == 0.0);
  CHECK(log_map(p, -p).norm() == Approx(std::numbers::pi));
  CHECK(angle_between(Vec3(1, 0, 0), Vec3(1, 1e-9, 0).normalized()) == Approx(1e-9).epsilon(1e-6));
}

TEST_CASE("spherical coordinates round trip - tangent frames are orthonormal everywhere", "[sphere]") {
  for (double t : {0.0, 1e-8, 0.7, 1.5707963, 3.0, std::numbers::pi})
    for (double ph : {0.0, 1.0, 3.14159, 6.2}) {
      const Vec3 p = from_spherical(t, ph);
      double t2, p2;
      to_spherical(p, t2, p2);
      CHECK(std::abs(t2 - t) < kTol);
      if (std::sin(t) > 1e-6) CHECK(std::abs(p2 - ph) < 1e-9);
      Vec3 a, b;
      tangent_frame(p, a, b);
      CHECK(std::abs(a.dot(p)) < kTol);
      CHECK(std::abs(b.dot(p)) < kTol);
      CHECK(std::abs(a.dot(b)) < kTol);
      CHECK((a.cross(b) - p).norm() < kTol);
    }
}

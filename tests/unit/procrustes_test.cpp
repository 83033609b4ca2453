// Procrustes: a planted rotation is recovered; never a reflection.
#include <Eigen/Geometry>
#include <random>

#include "atlas/qmap/procrustes.h"
#include "atlas/qmap/surface.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

namespace {
Rotation random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  Eigen::Quaterniond q(nd(rng), nd(rng), nd(rng), nd(rng));
  return q.normalized().toRotationMatrix();
}
// The SVD of a well-conditioned 3x3 cross-covariance recovers the rotation to round-off; the
// acceptance bound is 1e-8.
constexpr double kRotationTol = 1e-8;
}  // namespace

TEST_CASE("Procrustes on q-maps recovers a planted rotation to 1e-8", "[qmap]") {
  const sphere::Grid g;
  const auto shape = synth::creature();
  const Points f = qmap::normalise(g, synth::sample_grid(g, shape));
  const Points q1 = qmap::q_map(g, f);
  std::mt19937_64 rng(42);
  for (int t = 0; t < 10; ++t) {
    const Rotation R = random_rotation(rng);
    // f2 = R^T f, so the optimal rotation of f2 onto f is R; q rotates with f
    const Points q2 = qmap::q_map(g, qmap::rotate(R.transpose(), f));
    const Rotation O = qmap::optimal_rotation(g, q1, q2);
    INFO("trial " << t << " error " << (O - R).norm());
    CHECK((O - R).cwiseAbs().maxCoeff() < kRotationTol);
    CHECK(O.determinant() == Approx(1.0));
  }
}

TEST_CASE("Procrustes never returns a reflection", "[qmap]") {
  // y is a mirror image of x: the best proper rotation still has det +1
  Points x(4, 3), y(4, 3);
  x << 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  y = x;
  y.col(2) *= -1;
  const Rotation O = qmap::optimal_rotation(x, y);
  CHECK(O.determinant() == Approx(1.0));
  CHECK((O * O.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK_THROWS_AS(qmap::optimal_rotation(x, Points(3, 3)), InvalidArgument);
}

// The most typical shape of a collection against planted truths: shapes whose landmark distances
// are one matrix scaled by 1 + x_k pairwise differ by |x_a - x_b| / (1 + (x_a + x_b) / 2), so the
// medoid is the shape whose x is the median (for small x); the spread is symmetric in the others'
// order, zero for identical shapes, scale-free; bad input is refused.
#include <catch2/catch.hpp>

#include <cmath>

#include "atlas/core/error.h"
#include "atlas/landmarks/typical_shape.h"
#include "atlas/synth/shapes.h"

using namespace atlas;

namespace {
Eigen::MatrixXd base_distances() {
  // 5 landmarks on a bent line: a valid distance matrix (of points in the plane)
  Eigen::MatrixXd p(5, 2);
  p << 0, 0, 1, 0.2, 2, 0.1, 2.5, 1.3, 3.1, 2.2;
  Eigen::MatrixXd d(5, 5);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) d(i, j) = (p.row(i) - p.row(j)).norm();
  return d;
}
}  // namespace

TEST_CASE("typical shape: the median of planted scalings", "[landmarks][typical]") {
  const Eigen::MatrixXd d = base_distances();
  const std::vector<double> x = {0.03, -0.02, 0.005, 0.08, -0.04};  // median 0.005: shape 2
  std::vector<Eigen::MatrixXd> shapes;
  for (double xi : x) shapes.push_back(d * (1 + xi));
  CHECK(landmarks::typical_shape(shapes) == 2);
  const std::vector<double> s = landmarks::landmark_distance_spread(shapes);
  // the spread in closed form: mean over b of |x_a - x_b| / (1 + (x_a + x_b) / 2) (every pair's
  // relative difference is that one number); 1e-14 allows for the sums' round-off
  for (size_t a = 0; a < x.size(); ++a) {
    double want = 0;
    for (size_t b = 0; b < x.size(); ++b)
      if (a != b) want += std::abs(x[a] - x[b]) / (1 + 0.5 * (x[a] + x[b]));
    CHECK(s[a] == Approx(want / 4).margin(1e-14));
  }
  // the same collection scaled as a whole (units) and listed in another order
  std::vector<Eigen::MatrixXd> other = {shapes[3], shapes[2], shapes[0], shapes[4], shapes[1]};
  for (auto& m : other) m *= 7.5;
  CHECK(landmarks::typical_shape(other) == 1);
  // identical shapes: zero spread, the first one
  CHECK(landmarks::landmark_distance_spread({d, d, d}) == std::vector<double>{0.0, 0.0, 0.0});
  CHECK(landmarks::typical_shape({d, d, d}) == 0);
  CHECK(landmarks::landmark_distance_spread({d}) == std::vector<double>{0.0});
}

TEST_CASE("typical shape: bad input", "[landmarks][typical]") {
  const Eigen::MatrixXd d = base_distances();
  CHECK_THROWS_AS(landmarks::typical_shape({}), InvalidArgument);
  CHECK_THROWS_AS(landmarks::typical_shape({d, d.topLeftCorner(4, 4)}), InvalidArgument);  // sizes differ
  CHECK_THROWS_AS(landmarks::typical_shape({d.leftCols(4)}), InvalidArgument);             // not square
  CHECK_THROWS_AS(landmarks::typical_shape({Eigen::MatrixXd::Zero(1, 1)}), InvalidArgument);  // one landmark
  Eigen::MatrixXd bad = d;
  bad(1, 2) = std::nan("");
  CHECK_THROWS_AS(landmarks::typical_shape({d, bad}), InvalidArgument);
  bad(1, 2) = -1;
  CHECK_THROWS_AS(landmarks::typical_shape({d, bad}), InvalidArgument);
}

TEST_CASE("typical shape: landmark distances in units of sqrt(area)", "[landmarks][typical]") {
  const mesh::TriMesh m = synth::icosphere(3);
  mesh::TriMesh big = m;
  big.V *= 3.7;
  const std::vector<int> lm = {0, 5, 17, 200};
  const Eigen::MatrixXd a = landmarks::scaled_landmark_distances(m, lm), b = landmarks::scaled_landmark_distances(big, lm);
  // scale-free up to the round-off of the sums (1e-12 relative)
  CHECK((a - b).cwiseAbs().maxCoeff() <= 1e-12 * a.maxCoeff());
  CHECK(a.diagonal().cwiseAbs().maxCoeff() == 0.0);
  CHECK((a - a.transpose()).cwiseAbs().maxCoeff() <= 1e-12);
  // two antipodal-ish points of the unit sphere (area 4 pi) are at most pi / sqrt(4 pi) apart on
  // the surface; edge paths are longer by at most a few percent at this level (10%)
  CHECK(a.maxCoeff() <= 1.1 * M_PI / std::sqrt(4 * M_PI));
  CHECK_THROWS_AS(landmarks::scaled_landmark_distances(m, {0, 1 << 20}), InvalidArgument);
}

// Statistics on the shape space: the Karcher mean (planted: copies of one shape; two shapes: the
// geodesic midpoint) and tangent PCA (planted directions, metric orthonormality, exact
// reconstruction, sampling).
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "atlas/core/threads.h"

#include "atlas/qmap/surface.h"
#include "atlas/shape_space/shape_distance.h"
#include "atlas/shape_space/tangent_space.h"
#include "atlas/stats/classify.h"
#include "atlas/stats/karcher_mean.h"
#include "atlas/stats/tangent_pca.h"
#include "atlas/synth/shapes.h"
#include "planted.h"
#include "test_support.h"

using namespace atlas;
using shape_space::PreShape;

namespace {

PreShape creature(const sphere::Grid& g, const synth::CreatureOptions& o = {}) {
  return PreShape::normalised(g, synth::sample_grid(g, synth::creature(o)));
}

double distance(const PreShape& a, const PreShape& b) {
  shape_space::DistanceOptions o;
  o.landmarks = a.landmarks();
  return shape_space::shape_distance(a.grid(), a.surface(), b.surface(), o).distance;
}

bool never_rises(const stats::KarcherResult& r) {
  for (size_t i = 1; i < r.trace.size(); ++i)
    if (r.trace[i].sum_squares > r.trace[i - 1].sum_squares) return false;
  return true;
}

// A smooth tangent field at mu: a low-degree polynomial in the surface's own coordinates,
// projected onto the pre-shape tangent space.
Points smooth_field(const PreShape& mu, const Eigen::Matrix3d& A, const Vec3& b) {
  const Points& f = mu.surface();
  Points v(f.rows(), 3);
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    const Vec3 x = f.row(i);
    v.row(i) = (A * x + b * x.squaredNorm()).transpose();
  }
  return shape_space::project_tangent(mu, v);
}

}  // namespace

TEST_CASE("tangent PCA recovers two planted directions, metric-orthonormal, sorted, reconstructing exactly",
          "[stats]") {
  const sphere::Grid g(36, 72);
  const PreShape mu = creature(g);
  Eigen::Matrix3d A1, A2, A3;
  A1 << 0, 1, 0, 1, 0, 0, 0, 0, 0.5;
  A2 << 0.3, 0, 1, 0, -0.4, 0, 1, 0, 0;
  A3 << 0, 0, 0, 0, 0, 1, 0, -1, 0;
  Points e1 = smooth_field(mu, A1, Vec3(0.2, 0, 0)), e2 = smooth_field(mu, A2, Vec3(0, 0, 0.3));
  Points e3 = smooth_field(mu, A3, Vec3(0, 0.1, 0));
  // metric-orthonormal planted directions (Gram-Schmidt in <<., .>>_mu)
  e1 /= shape_space::norm(mu, e1);
  e2 -= shape_space::inner(mu, e2, e1) * e1;
  e2 /= shape_space::norm(mu, e2);
  e3 -= shape_space::inner(mu, e3, e1) * e1 + shape_space::inner(mu, e3, e2) * e2;
  e3 /= shape_space::norm(mu, e3);
  // 12 vectors: standard deviations 0.05 and 0.025 along e1, e2, and 0.004 of noise along e3
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  std::vector<Points> v;
  for (int i = 0; i < 12; ++i) v.push_back(0.05 * nd(rng) * e1 + 0.025 * nd(rng) * e2 + 0.004 * nd(rng) * e3);
  const stats::TangentPca p = stats::tangent_pca(mu, v);
  REQUIRE(p.variance.size() == 3);  // three directions carry variance, the rest is round-off
  for (Eigen::Index k = 0; k + 1 < p.variance.size(); ++k) CHECK(p.variance[k] >= p.variance[k + 1]);
  CHECK(p.variance.minCoeff() >= 0);
  const Eigen::VectorXd ex = p.explained();
  CHECK(ex[0] + ex[1] >= 0.95);
  // alignment with the planted directions in the metric; 0.9 as the issue asks (the sample of 12
  // mixes e1 and e2 a little: their sample variances are not exactly 4 : 1)
  CHECK(std::abs(shape_space::inner(mu, p.modes[0], e1)) >= 0.9);
  CHECK(std::abs(shape_space::inner(mu, p.modes[1], e2)) >= 0.9);
  // metric-orthonormal to round-off (1e-10: sums of 12 products of O(1) terms)
  const Eigen::MatrixXd G = shape_space::gram(mu, p.modes);
  CHECK((G - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff() < 1e-10);
  // every v_i = sum_k s_ik e_k (all modes kept); relative 1e-9
  for (size_t i = 0; i < v.size(); ++i) {
    const Points back = stats::combine_modes(p, p.scores.row(static_cast<Eigen::Index>(i)).transpose());
    CHECK(shape_space::norm(mu, back - v[i]) <= 1e-9 * shape_space::norm(mu, v[i]));
  }
  // the variance of the scores is lambda (1/(n-1), not centred)
  for (Eigen::Index k = 0; k < 3; ++k) CHECK(p.scores.col(k).squaredNorm() / 11 == Approx(p.variance[k]).epsilon(1e-10));
  // samples: the same seed gives the same vectors; their spread follows the variances
  const auto s1 = stats::sample_tangent(p, 400, 9), s2 = stats::sample_tangent(p, 400, 9);
  CHECK((s1[17].array() == s2[17].array()).all());
  double var0 = 0;
  for (const auto& s : s1) var0 += std::pow(shape_space::inner(mu, s, p.modes[0]), 2);
  var0 /= 400;
  // 400 samples: the variance estimate has a relative standard error sqrt(2/400) = 7%; 25% is 3.5 of them
  CHECK(var0 == Approx(p.variance[0]).epsilon(0.25));
  // keeping fewer modes
  CHECK(stats::tangent_pca(mu, v, 2).modes.size() == 2);
}

TEST_CASE("tangent PCA of a shape family generated along two known directions finds them", "[stats][slow]") {
  // The family: shapes f_i = exp_mu(a_i e1 + b_i e2 + c_i e3) with standard deviations 0.03, 0.015
  // and 0.002 along metric-orthonormal directions, analysed as data: each shape's log map at mu
  // (registration included) and the tangent PCA of those shooting vectors.
  // The directions must be shape changes, not re-parameterisations: registration removes from a
  // deformation its part along the orbit of the re-parameterisations (in the q-map metric even a
  // normal displacement has one, since moving area around the sphere changes |a| as a growth
  // does: registered, the smooth fields of the test above lost up to a third of their length).
  // So each smooth field x is made horizontal first, h = log_mu(exp_mu(eps x)) / eps (its
  // registered first-order part), and the h are orthonormalised in the metric.
  const sphere::Grid g(36, 72);
  const PreShape mu = creature(g);
  const shape_space::LogOptions lo = stats::KarcherOptions::default_log();
  Eigen::Matrix3d A1, A2, A3;
  A1 << 0, 1, 0, 1, 0, 0, 0, 0, 0.5;
  A2 << 0.3, 0, 1, 0, -0.4, 0, 1, 0, 0;
  A3 << 0, 0, 0, 0, 0, 1, 0, -1, 0;
  std::vector<Points> e = {smooth_field(mu, A1, Vec3(0.2, 0, 0)), smooth_field(mu, A2, Vec3(0, 0, 0.3)),
                           smooth_field(mu, A3, Vec3(0, 0.1, 0))};
  constexpr double eps = 0.01;
  for (auto& x : e) {
    x /= shape_space::norm(mu, x);
    const shape_space::ExpResult ex = shape_space::exp_map(mu, eps * x);
    REQUIRE(ex.status == shape_space::ExpStatus::Converged);
    x = shape_space::log_map(mu, PreShape::normalised(g, ex.f, mu.landmarks()), lo).v / eps;
  }
  for (size_t a = 0; a < e.size(); ++a) {  // Gram-Schmidt in the metric
    for (size_t b = 0; b < a; ++b) e[a] -= shape_space::inner(mu, e[a], e[b]) * e[b];
    e[a] /= shape_space::norm(mu, e[a]);
  }
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd;
  std::vector<Points> logs;
  for (int i = 0; i < 10; ++i) {
    const Points v = 0.03 * nd(rng) * e[0] + 0.015 * nd(rng) * e[1] + 0.002 * nd(rng) * e[2];
    const shape_space::ExpResult ex = shape_space::exp_map(mu, v);
    REQUIRE(ex.status == shape_space::ExpStatus::Converged);
    logs.push_back(shape_space::log_map(mu, PreShape::normalised(g, ex.f, mu.landmarks()), lo).v);
  }
  const stats::TangentPca p = stats::tangent_pca(mu, logs);
  const Eigen::VectorXd ex = p.explained();
  const double c1 = std::abs(shape_space::inner(mu, p.modes[0], e[0])), c2 = std::abs(shape_space::inner(mu, p.modes[1], e[1]));
  WARN("shape family along two directions: explained " << ex[0] << ", " << ex[1] << " (sum " << ex[0] + ex[1]
                                                       << "); |cos| with the planted directions " << c1 << ", " << c2);
  // the bounds: 95% in the first two modes, |cos| >= 0.9 in the metric
  CHECK(ex[0] + ex[1] >= 0.95);
  CHECK(c1 >= 0.9);
  CHECK(c2 >= 0.9);
  for (Eigen::Index k = 0; k + 1 < p.variance.size(); ++k) CHECK(p.variance[k] >= p.variance[k + 1]);
  CHECK(p.variance.minCoeff() >= 0);
  // all modes kept: every shooting vector is reproduced (relative 1e-9, sums of 10 terms)
  for (size_t i = 0; i < logs.size(); ++i) {
    const Points back = stats::combine_modes(p, p.scores.row(static_cast<Eigen::Index>(i)).transpose());
    CHECK(shape_space::norm(mu, back - logs[i]) <= 1e-9 * shape_space::norm(mu, logs[i]));
  }
}

TEST_CASE("the Karcher mean of two shapes is their geodesic midpoint, equidistant from both", "[stats][slow]") {
  const sphere::Grid g(36, 72);
  const PreShape a = creature(g);
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {50, 50, -40, -40};
  bent.tail_bend_deg = 40;
  const PreShape b = creature(g, bent);
  const stats::KarcherResult r = stats::karcher_mean({a, b});
  CHECK(never_rises(r));
  // The reference geodesic: the shorter of the direct one (its own registration) and the one
  // between a and b as the mean's log maps registered them (both in the mean's parameterisation,
  // no further registration). A registration can stop in a local minimum, and a Karcher mean
  // that finds a better correspondence through its iterates is the midpoint of that shorter
  // geodesic, not of the direct one (measured: the direct path 4% longer than d(mean,a) + d(mean,b)).
  const auto ab = shape_space::shape_distance(g, a.surface(), b.surface());
  const geodesic::PathResult via_mean =
      geodesic::straighten(g, r.logs[0].registration.registered, r.logs[1].registration.registered);
  const bool direct = ab.distance <= via_mean.length;
  const std::vector<Points>& path = direct ? ab.path.path : via_mean.path;
  const size_t T = path.size() - 1;
  // the geodesic runs in the pre-shape space, so its midpoint is a pre-shape as it stands
  const Points& mid = path[T / 2];
  CHECK(std::abs(qmap::surface_area(g, mid) - 1) < 1e-12);
  const double dab = direct ? ab.distance : via_mean.length;
  // the direct geodesic's midpoint is in a's parameterisation, which the mean's is only up to
  // the log maps' re-registration of a: compared in shape space (registered); the other is in the
  // mean's parameterisation already
  const double dm = direct ? shape_space::shape_distance(g, r.mean.surface(), mid).distance
                           : geodesic::straighten(g, r.mean.surface(), mid).length;
  WARN("reference geodesic: " << (direct ? "direct" : "between the log maps' registrations") << ", length " << dab
                              << " (direct " << ab.distance << ", via the mean " << via_mean.length << ")");
  // d(mean, x): every computed distance is the length of a path to a registered x, so an upper
  // bound of the distance up to the path's convergence; the estimate is the smaller of the
  // descent's log map and a fresh symmetric distance (two registrations)
  const double fa = shape_space::shape_distance(g, r.mean.surface(), a.surface()).distance;
  const double fb = shape_space::shape_distance(g, r.mean.surface(), b.surface()).distance;
  const double da = std::min(r.logs[0].distance, fa), db = std::min(r.logs[1].distance, fb);
  WARN("two creatures: d(a,b) = " << dab << "; mean after " << r.trace.size() - 1 << " steps (" << to_string(r.status) << ", "
                                  << r.seconds << " s): d(mean, geodesic midpoint) = " << dm << " (" << dm / dab
                                  << " of d); d(mean, a) = " << da << " (log map " << r.logs[0].distance << ", fresh " << fa
                                  << "), d(mean, b) = " << db << " (log map " << r.logs[1].distance << ", fresh " << fb
                                  << "): |d_a - d_b| = " << std::abs(da - db) / dab << " of d");
  // the bounds: 5% of d. Measured 0.35% and 1.4% (the geodesic between the log maps'
  // registrations, 2.6% shorter than the direct one): the split of the distances carries the
  // registrations' error (fresh registrations onto the mean give 0.0091 and 0.0098), the midpoint
  // itself does not
  CHECK(dm <= 0.05 * dab);
  CHECK(std::abs(da - db) <= 0.05 * dab);
  // the triangle inequality bounds F below by d^2 / 2 up to the distances' own error (~1%)
  CHECK(da * da + db * db <= 1.03 * dab * dab / 2);
}

TEST_CASE("the Karcher mean of rotated, re-parameterised copies of one shape is that shape", "[stats][slow]") {
  const sphere::Grid g;
  std::vector<PreShape> copies;
  test::Planted P0 = test::make_planted(g, 0.3, 1);
  const PreShape original(g, P0.f1, P0.landmarks);
  for (unsigned seed : {1u, 2u, 3u}) {
    const test::Planted P = seed == 1 ? P0 : test::make_planted(g, 0.3, seed);
    copies.push_back(PreShape::normalised(g, P.f2, P.landmarks));
  }
  const stats::KarcherResult r = stats::karcher_mean(copies);
  CHECK(never_rises(r));
  const double d = distance(r.mean, original);
  WARN("planted copies: mean after " << r.trace.size() - 1 << " steps (" << to_string(r.status) << ", " << r.seconds
                                     << " s); F " << r.trace.front().sum_squares << " -> " << r.trace.back().sum_squares
                                     << "; d(mean, shape) = " << d);
  // docs/geodesics.md: a planted copy lies 0.0114 from its shape, the resampling floor (the
  // q-map distance at the exact answer) is 0.0159 on this grid
  CHECK(d < 0.0159);
  for (const auto& l : r.logs) CHECK(l.distance < 0.0159);  // every copy is as close to the mean
}

TEST_CASE("the Karcher mean is bitwise the same on 1 and 2 threads", "[stats]") {
  const sphere::Grid g(16, 32);
  std::vector<PreShape> shapes;
  for (double bend : {0.0, 30.0, -20.0}) {
    synth::CreatureOptions o;
    o.leg_bend_deg = {bend, 15, -15, -bend};
    shapes.push_back(creature(g, o));
  }
  stats::KarcherOptions ko;
  ko.max_iterations = 2;
  // progress: log_maps counts every log map of every round (rejected trial steps included), never
  // goes back, and ends at the same count on any thread count
  std::vector<int> seen[2];
  auto on = [&](int t) { return [&seen, t](const stats::KarcherProgress& p) { seen[t].push_back(p.log_maps); }; };
  const stats::KarcherResult a = test::with_threads(1, [&] { return stats::karcher_mean(shapes, ko, on(0)); });
  const stats::KarcherResult b = test::with_threads(2, [&] { return stats::karcher_mean(shapes, ko, on(1)); });
  REQUIRE(a.trace.size() == b.trace.size());
  CHECK((a.mean.surface().array() == b.mean.surface().array()).all());
  for (size_t i = 0; i < a.trace.size(); ++i) CHECK(a.trace[i].sum_squares == b.trace[i].sum_squares);
  int rounds = 1;
  for (size_t i = 1; i < a.trace.size(); ++i) rounds += 1 + a.trace[i].rejected;
  if (a.status == stats::KarcherStatus::NoDescent) rounds += ko.max_halvings + 1;
  for (const auto& s : seen) {
    REQUIRE(!s.empty());
    CHECK(std::is_sorted(s.begin(), s.end()));
    CHECK(s.back() == rounds * static_cast<int>(shapes.size()));
  }
}

TEST_CASE("classical MDS reproduces a Euclidean configuration, and k-NN leave-one-out finds planted clusters", "[stats]") {
  // 9 points in the plane: their distance matrix is Euclidean of dimension 2, so MDS in 2-D
  // returns the configuration up to a rigid motion: every distance to round-off (1e-10)
  std::mt19937_64 rng(4);
  std::normal_distribution<double> nd;
  Eigen::MatrixXd P(9, 2);
  for (int i = 0; i < 9; ++i) P.row(i) << nd(rng) + 5.0 * (i % 3), nd(rng) + 4.0 * (i % 3 == 1);
  Eigen::MatrixXd D(9, 9);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) D(i, j) = (P.row(i) - P.row(j)).norm();
  const Eigen::MatrixXd X = stats::classical_mds(D, 2);
  double worst = 0;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) worst = std::max(worst, std::abs((X.row(i) - X.row(j)).norm() - D(i, j)));
  CHECK(worst < 1e-10);
  // asked for more dimensions than the plane: the first two are the same, the others exactly 0
  // (their eigenvalues are round-off, about 1e-15 of the largest, not coordinates)
  const Eigen::MatrixXd X4 = stats::classical_mds(D, 4);
  CHECK(X4.leftCols(2) == X);
  CHECK(X4.rightCols(2).cwiseAbs().maxCoeff() == 0.0);
  CHECK(stats::classical_mds(D, 12).rightCols(10).cwiseAbs().maxCoeff() == 0.0);  // 9 points: at most 8
  // three well separated clusters (i % 3): every shape's nearest neighbours are of its class
  std::vector<std::string> labels;
  for (int i = 0; i < 9; ++i) labels.push_back(std::string("c") + char('a' + i % 3));
  // nearest class mean on the same clusters: the cluster centres as the means (given out of
  // class order) classify every point right; moving one point next to another centre flips it
  Eigen::MatrixXd C(9, 3);
  const std::vector<std::string> mean_classes = {"cc", "ca", "cb"};
  Eigen::MatrixXd centres(3, 2);
  for (int c = 0; c < 3; ++c) {
    const int cls = mean_classes[static_cast<size_t>(c)][1] - 'a';
    centres.row(c) << 5.0 * cls, 4.0 * (cls == 1);
  }
  for (int i = 0; i < 9; ++i)
    for (int c = 0; c < 3; ++c) C(i, c) = (P.row(i) - centres.row(c)).norm();
  const stats::LooResult nm = stats::nearest_mean(C, labels, mean_classes);
  CHECK(nm.accuracy == 1.0);
  CHECK(nm.classes == std::vector<std::string>{"ca", "cb", "cc"});
  C.row(0) << 1.0, 2.0, 0.5;  // shape 0 (class ca) nearest to the cb mean (means: cc, ca, cb)
  const stats::LooResult flipped = stats::nearest_mean(C, labels, mean_classes);
  CHECK(flipped.confusion(0, 1) == 1);
  CHECK(flipped.accuracy == Approx(8.0 / 9));
  CHECK_THROWS(stats::nearest_mean(C, labels, {"ca", "ca", "cb"}));
  for (int k : {1, 2}) {
    const stats::LooResult r = stats::knn_leave_one_out(D, labels, k);
    CHECK(r.accuracy == 1.0);
    CHECK(r.confusion.trace() == 9);
    CHECK(r.classes == std::vector<std::string>{"ca", "cb", "cc"});
  }
  // a shape labelled wrongly is predicted as the class it sits in, and counted as an error
  labels[0] = "cb";
  const stats::LooResult r = stats::knn_leave_one_out(D, labels, 1);
  CHECK(r.predicted[0] == 0);  // "ca": its neighbours' class
  CHECK(r.confusion(1, 0) == 1);
  CHECK(r.accuracy < 1.0);
  // a new shape at shape 4's place (distance 0 to it) takes its class
  CHECK(stats::knn_predict(D.row(4).transpose(), labels, 1) == labels[4]);
}

// The shape-space layer: pre-shape checks, the pull-back metric against finite differences of Q,
// the tangent projection, and the exp and log maps against each other and the straight line.
#include <omp.h>

#include "atlas/core/threads.h"

#include "atlas/basis/real_sh.h"
#include "atlas/geodesic/path_straightening.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/qmap/surface.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/log_map.h"
#include "atlas/shape_space/tangent_space.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
using shape_space::PreShape;

namespace {
// A smooth tangent field: harmonics of degree <= 4 in each coordinate, seeded, of metric size `size`.
Points smooth_field(const PreShape& mu, unsigned seed, double size) {
  const Points r = test::random_vectors(basis::sh_count(4), seed);
  const Points v = basis::sh_values(4, mu.grid().points()) * r;
  return v * (size / shape_space::norm(mu, v));
}

PreShape creature(const sphere::Grid& g, const synth::CreatureOptions& o = {}) {
  return PreShape::normalised(g, synth::sample_grid(g, synth::creature(o)));
}

double q_distance(const sphere::Grid& g, const Points& a, const Points& b) {
  return sphere::norm(g, qmap::q_map(g, a) - qmap::q_map(g, b));
}
}  // namespace

TEST_CASE("pre-shapes: the invariants are checked once, copies share their data", "[shape_space]") {
  const sphere::Grid g(24, 48);
  const Points raw = synth::sample_grid(g, synth::ellipsoid(1, 2, 3));
  CHECK_THROWS_AS(PreShape(g, raw), NumericalError);  // not normalised
  CHECK_THROWS_WITH(PreShape(g, raw), Catch::Contains("not normalised (centroid") && Catch::Contains("the tolerance is 1e-08"));
  qmap::Normalisation nz;
  const PreShape p = PreShape::normalised(g, raw, Points(), &nz);
  CHECK(qmap::surface_area(g, p.surface()) == Approx(1.0).epsilon(1e-12));
  CHECK(nz.scale == Approx(std::sqrt(qmap::surface_area(g, raw))).epsilon(1e-12));
  CHECK(sphere::norm(g, p.q() - qmap::q_map(g, p.surface())) == 0.0);
  const PreShape copy = p;
  CHECK(&copy.surface() == &p.surface());
  Points bad = p.surface();
  bad(3, 1) = std::nan("");
  CHECK_THROWS_AS(PreShape(g, bad), NumericalError);
  CHECK_THROWS_AS(PreShape(g, Points(p.surface().topRows(10))), InvalidArgument);
  // landmarks must be unit vectors at grid nodes
  Points lm(1, 3);
  lm << 0.3, 0.4, 0.5;
  CHECK_THROWS_AS(PreShape(g, p.surface(), lm), InvalidArgument);
  const Points nodes = sphere::standard_layout(g, 4);
  const PreShape with = PreShape(g, p.surface(), nodes);
  CHECK(with.landmark_nodes().size() == 4);
  CHECK((g.points().row(with.landmark_nodes()[2]) - nodes.row(2)).norm() < 1e-12);
}

TEST_CASE("the pull-back metric is the derivative of Q, and rotation invariant", "[shape_space]") {
  // <<v, w>> = <dQ v, dQ w> against central differences of Q: the difference quotients
  // (Q(mu + h v) - Q(mu - h v)) / 2h have an O(h^2) error, so the mismatch must fall ~100x per
  // decade of h (>= 30x accepted) and be below 1e-6 relative at h = 1e-3 (smooth v, w of size 0.05).
  const sphere::Grid g(36, 72);
  const PreShape mu = creature(g);
  const Points v = smooth_field(mu, 3, 0.05), w = smooth_field(mu, 4, 0.05);
  const double exact = shape_space::inner(mu, v, w);
  double prev = 0;
  for (double h : {1e-1, 1e-2, 1e-3}) {
    const Points dv = (qmap::q_map(g, mu.surface() + h * v) - qmap::q_map(g, mu.surface() - h * v)) / (2 * h);
    const Points dw = (qmap::q_map(g, mu.surface() + h * w) - qmap::q_map(g, mu.surface() - h * w)) / (2 * h);
    const double rel = std::abs(sphere::inner(g, dv, dw) - exact) / (shape_space::norm(mu, v) * shape_space::norm(mu, w));
    INFO("h " << h << ": relative mismatch " << rel);
    if (prev > 0) CHECK(prev / rel > 30);
    prev = rel;
  }
  CHECK(prev < 1e-6);
  // Gram matrix = pairwise inner products
  const Eigen::MatrixXd G = shape_space::gram(mu, {v, w});
  CHECK(G(0, 1) == Approx(exact).epsilon(1e-12));
  CHECK(G(1, 1) == Approx(std::pow(shape_space::norm(mu, w), 2)).epsilon(1e-12));
  // rotating the shape and both vectors leaves the metric unchanged (Q(O f) = O Q(f)): round-off
  const Rotation O = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const PreShape rotated(g, qmap::rotate(O, mu.surface()));
  CHECK(shape_space::inner(rotated, qmap::rotate(O, v), qmap::rotate(O, w)) == Approx(exact).epsilon(1e-12));
}

TEST_CASE("project_tangent lands in the tangent space of the pre-shapes, metric-orthogonally", "[shape_space]") {
  const sphere::Grid g(36, 72);
  const PreShape mu = creature(g);
  // the constraint derivatives are the derivatives of the discrete centroid and area: O(h^2) check
  const Points v = smooth_field(mu, 8, 0.05) + 0.02 * mu.surface() + Points(Points::Ones(g.size(), 3) * 0.01);
  const Eigen::Vector4d dc = shape_space::constraint_derivative(mu, v);
  const double h = 1e-4;
  const Vec3 c_fd = (qmap::centroid(g, mu.surface() + h * v) * qmap::surface_area(g, mu.surface() + h * v) -
                     qmap::centroid(g, mu.surface() - h * v) * qmap::surface_area(g, mu.surface() - h * v)) / (2 * h);
  const double a_fd = (qmap::surface_area(g, mu.surface() + h * v) - qmap::surface_area(g, mu.surface() - h * v)) / (2 * h);
  CHECK((dc.head<3>() - c_fd).norm() <= 1e-6 * dc.norm());
  CHECK(std::abs(dc[3] - a_fd) <= 1e-6 * dc.norm());
  // the projection satisfies the constraints (to round-off relative to v's), is idempotent, and
  // removes a component metric-orthogonal to tangent vectors in its correction space
  const Points p = shape_space::project_tangent(mu, v);
  const Eigen::Vector4d dp = shape_space::constraint_derivative(mu, p);
  INFO("constraints before " << dc.transpose() << ", after " << dp.transpose());
  CHECK(dp.norm() <= 1e-10 * dc.norm());
  const Points pp = shape_space::project_tangent(mu, p);
  CHECK(shape_space::norm(mu, pp - p) <= 1e-10 * shape_space::norm(mu, p));
  // v - p is in the span of the metric normals, so it is orthogonal to every tangent vector of
  // the correction space (harmonics of degree <= 8 and mu): test with a projected smooth field
  const Points t = shape_space::project_tangent(mu, smooth_field(mu, 9, 0.05));
  CHECK(std::abs(shape_space::inner(mu, v - p, t)) <= 1e-10 * shape_space::norm(mu, v - p) * shape_space::norm(mu, t));
  // v itself lies in that space (degree 4, mu and a constant), so Pythagoras holds exactly
  const double n2 = std::pow(shape_space::norm(mu, v), 2), p2 = std::pow(shape_space::norm(mu, p), 2);
  CHECK(n2 == Approx(p2 + std::pow(shape_space::norm(mu, v - p), 2)).epsilon(1e-10));
  CHECK(p2 < n2);
}

TEST_CASE("exp: zero is mu, small steps are the straight line to second order, the length is ||v||", "[shape_space]") {
  const sphere::Grid g(36, 72);
  const PreShape mu = creature(g);
  const shape_space::ExpResult zero = shape_space::exp_map(mu, Points::Zero(g.size(), 3));
  CHECK(zero.f == mu.surface());
  // the geodesic leaves the line mu + t v at second order (its acceleration): the gap must fall
  // ~4x per halving of t (3..5 accepted: higher orders still show at t = 0.02)
  const Points v = shape_space::project_tangent(mu, smooth_field(mu, 5, 1.0));
  double prev = 0;
  for (double t : {0.04, 0.02, 0.01}) {
    const shape_space::ExpResult e = shape_space::exp_map(mu, t * v);
    REQUIRE(e.status == shape_space::ExpStatus::Converged);
    const double gap = q_distance(g, e.f, mu.surface() + t * v);
    INFO("t " << t << ": gap " << gap << ", length " << e.length << " (||tv|| " << t * shape_space::norm(mu, v) << "), E/l^2 " << e.energy / (e.length * e.length)
              << ", " << e.shots << " shots, " << e.newton_iterations << " Newton, " << e.cg_iterations << " GMRES, " << e.seconds << " s");
    // the length matches ||t v||_mu to the length tolerance (1e-8); the speed is constant to the
    // discretisation (E / l^2 = 1 + O(variation of the segments), measured below 1e-5)
    CHECK(e.length == Approx(t * shape_space::norm(mu, v)).epsilon(1e-7));
    CHECK(e.energy / (e.length * e.length) - 1 < 1e-4);
    if (prev > 0) {
      CHECK(prev / gap > 3);
      CHECK(prev / gap < 5);
    }
    prev = gap;
  }
}

TEST_CASE("exp and log are inverse: log(exp(v)) = v and exp(log(f)) = f on a synthetic pair", "[shape_space][slow]") {
  const sphere::Grid g;
  const PreShape mu = creature(g);
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {60, 15, -15, -15};
  const PreShape f = creature(g, bent);
  // same parameterisation by construction: the log without registration is the straightening
  shape_space::LogOptions lo;
  lo.register_shapes = false;
  const shape_space::LogResult lg = shape_space::log_map(mu, f, lo);
  const shape_space::ExpResult back = shape_space::exp_map(mu, lg.v, shape_space::ExpOptions::matching(lo.path));
  REQUIRE(back.status == shape_space::ExpStatus::Converged);
  const double err = q_distance(g, back.f, f.surface()) / lg.distance;
  WARN("exp(log(f)): d = " << lg.distance << " (" << lg.path.iterations << " L-BFGS iterations, " << lg.path.seconds
                           << " s); exp misses f by " << err << " of d (" << back.shots << " shots, " << back.newton_iterations
                           << " Newton, " << back.cg_iterations << " GMRES, " << back.seconds << " s)");
  // the round trip is as good as the straightened path is stationary: the log preset stops at a
  // 1e-12 relative change of E, measured 3.4e-6 here; 1e-4 leaves a factor ~30 for other
  // summation orders
  CHECK(err < 1e-4);
  // log(exp(v)) = v for a shorter v (a quarter of the way): the straightening started from the
  // linear path finds the shot path again, so the shooting vector comes back to the same accuracy
  const Points v = 0.25 * lg.v;
  const shape_space::ExpResult shot = shape_space::exp_map(mu, v, shape_space::ExpOptions::matching(lo.path));
  REQUIRE(shot.status == shape_space::ExpStatus::Converged);
  // straighten back from mu to the endpoint (a pre-shape: the shot path stays in the pre-shapes)
  CHECK(std::abs(qmap::surface_area(g, shot.f) - 1) < 1e-12);
  const shape_space::LogResult raw = [&] {
    shape_space::LogResult r;
    r.path = geodesic::straighten(g, mu.surface(), shot.f, lo.path);
    r.v = r.path.shoot_a;
    return r;
  }();
  const double back_err = shape_space::norm(mu, raw.v - v) / shape_space::norm(mu, v);
  WARN("log(exp(v)): ||v|| = " << shape_space::norm(mu, v) << ", returned with relative error " << back_err);
  CHECK(back_err < 1e-4);  // measured 3.2e-6
}

TEST_CASE("exp gives bitwise the same path on 1 and 2 threads", "[shape_space]") {
  const sphere::Grid g(24, 48);
  const PreShape mu = creature(g);
  const Points v = shape_space::project_tangent(mu, smooth_field(mu, 6, 0.05));
  const shape_space::ExpResult a = test::with_threads(1, [&] { return shape_space::exp_map(mu, v); });
  const shape_space::ExpResult b = test::with_threads(2, [&] { return shape_space::exp_map(mu, v); });
  CHECK(a.f == b.f);
  CHECK(a.lambda == b.lambda);
}

TEST_CASE("exp with stop_on_failed_step: unchanged when the solves converge, one partial shot when one fails", "[shape_space]") {
  const sphere::Grid g(36, 72);
  const PreShape mu = creature(g);
  const Points v = shape_space::project_tangent(mu, smooth_field(mu, 5, 0.02));  // as in the first exp test
  shape_space::ExpOptions stop;
  stop.stop_on_failed_step = true;
  // every solve converges: the option must not change a bit
  const shape_space::ExpResult a = shape_space::exp_map(mu, v), b = shape_space::exp_map(mu, v, stop);
  REQUIRE(a.status == shape_space::ExpStatus::Converged);
  CHECK(b.status == shape_space::ExpStatus::Converged);
  CHECK(a.f == b.f);
  CHECK(a.shots == b.shots);
  // one Newton iteration per step cannot solve a long step to 1e-9: its first update is far above
  // 1e-3 of the segment, so the first step fails; the exp stops there, after one shot, with the
  // surfaces it reached (mu and F_1) and a finite f, where without the option it shoots on
  shape_space::ExpOptions one = stop;
  one.max_newton = 1;
  const Points w = shape_space::project_tangent(mu, smooth_field(mu, 7, 1.0));
  const shape_space::ExpResult c = shape_space::exp_map(mu, w, one);
  INFO("stopped: " << c.shots << " shots, " << c.path.size() << " surfaces, residual " << c.max_residual);
  CHECK(c.status == shape_space::ExpStatus::NotConverged);
  CHECK(c.shots == 1);
  CHECK(c.max_residual > 1e-3);
  CHECK(c.path.size() >= 2);
  CHECK(c.path.size() < static_cast<size_t>(one.steps + 1));
  CHECK(c.f.rows() == g.size());
  CHECK(c.f.allFinite());
  one.stop_on_failed_step = false;
  const shape_space::ExpResult d = shape_space::exp_map(mu, w, one);
  INFO("not stopped: " << d.shots << " shots, " << d.path.size() << " surfaces");
  CHECK(d.status == shape_space::ExpStatus::NotConverged);
  CHECK(d.shots > 1);
  CHECK(d.path.size() == static_cast<size_t>(one.steps + 1));
}

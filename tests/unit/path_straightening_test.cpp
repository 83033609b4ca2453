// Geodesics: the straightened path beats the linear one, has constant speed, keeps a bending
// limb's area; d(f, f) = 0; d(f, O (f o gamma)) is at the registration floor.
#include <omp.h>

#include "atlas/core/threads.h"

#include <numbers>

#include "atlas/shape_space/shape_distance.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"
#include "atlas/synth/shapes.h"
#include "planted.h"
#include "test_support.h"

using namespace atlas;

namespace {
// Area of the part of a surface parameterised by the cap of radius `radius` around `dir`.
double region_area(const sphere::Grid& g, const Points& f, const Vec3& dir, double radius) {
  const Eigen::VectorXd af = qmap::area_factor(g, f);
  double a = 0;
  for (int k = 0; k < g.size(); ++k)
    if (sphere::angle_between(g.points().row(k), dir) < radius) a += g.weights()[k] * af[k];
  return a;
}

// The creature and its copy with the front-left knee bent by 60 degrees, sampled on g and normalised.
std::pair<Points, Points> bent_knee_pair(const sphere::Grid& g) {
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {60, 15, -15, -15};
  return {qmap::normalise(g, synth::sample_grid(g, synth::creature())), qmap::normalise(g, synth::sample_grid(g, synth::creature(bent)))};
}
}  // namespace

TEST_CASE("a limb bending by 90 degrees: the geodesic is shorter, constant-speed, and keeps the limb's area",
          "[geodesic]") {
  const sphere::Grid g;
  synth::CreatureOptions straight, bent;
  straight.leg_bend_deg = {0, 15, -15, -15};
  bent.leg_bend_deg = {90, 15, -15, -15};
  const auto shape = synth::creature(straight);
  const Points f1 = qmap::normalise(g, synth::sample_grid(g, shape));
  const Points f2 = qmap::normalise(g, synth::sample_grid(g, synth::creature(bent)));
  // same parameterisation by construction: straighten directly (no registration)
  const geodesic::PathResult r = geodesic::straighten(g, f1, f2);
  INFO("length " << r.length << " (linear " << r.linear_length << ", chord " << r.chord << "), E " << r.energy
                 << " (linear " << r.linear_energy << "), E/l^2 " << r.speed_ratio() << ", " << r.iterations
                 << " iterations, " << r.seconds << " s");
  CHECK(r.energy <= r.linear_energy);
  CHECK(r.length <= r.linear_length);
  CHECK(std::abs(r.speed_ratio() - 1) <= 0.01);
  CHECK(r.length >= r.chord);  // exact: the discrete length is a sum of chords (triangle inequality)
  double e = 0, l = 0;
  geodesic::path_energy(g, r.path, e, l);
  CHECK(e == Approx(r.energy).epsilon(1e-12));
  // the bending leg (front left, its cap on S^2) keeps its area on the geodesic, shrinks on the line
  const Vec3 dir = shape.landmark_params.row(2);
  const double a0 = region_area(g, r.path.front(), dir, 0.45), a1 = region_area(g, r.path.back(), dir, 0.45);
  double geo_min = 1e9, lin_min = 1e9;
  std::string table;
  const int T = static_cast<int>(r.path.size()) - 1;
  for (int k = 0; k <= T; ++k) {
    const Points lin = (1 - double(k) / T) * f1 + (double(k) / T) * f2;
    const double ag = region_area(g, r.path[k], dir, 0.45) / (0.5 * (a0 + a1));
    const double al = region_area(g, lin, dir, 0.45) / (0.5 * (a0 + a1));
    geo_min = std::min(geo_min, ag);
    lin_min = std::min(lin_min, al);
    table += " " + std::to_string(ag).substr(0, 5) + "/" + std::to_string(al).substr(0, 5);
  }
  WARN("bent limb: leg area along the path, geodesic/linear, relative to the ends:" << table << "; min " << geo_min
                                                                                     << " vs " << lin_min
                                                                                     << "; whole-surface min area factor "
                                                                                     << r.min_area_factor << " vs "
                                                                                     << r.linear_min_area_factor
                                                                                     << "; length " << r.length << " vs "
                                                                                     << r.linear_length);
  CHECK(geo_min > lin_min);
  // shooting vectors carry the length as their metric norm
  CHECK(sphere::norm(g, qmap::dq(g, r.path.front(), r.shoot_a)) == Approx(r.length).epsilon(1e-10));
  CHECK(sphere::norm(g, qmap::dq(g, r.path.back(), r.shoot_b)) == Approx(r.length).epsilon(1e-10));
}

TEST_CASE("d(f, f) = 0 and d(f, O (f o gamma)) is at the registration floor", "[geodesic][slow]") {
  const test::Planted P = test::make_planted(sphere::Grid(), 0.5, 11);
  const sphere::Grid& g = P.grid;
  const shape_space::DistanceResult self = shape_space::shape_distance(g, P.f1, P.f1);
  CHECK(self.distance <= 1e-12);
  // f2 = O* (f1 o gamma*) sampled on the grid; with the landmarks at the standard positions
  shape_space::DistanceOptions o;
  o.landmarks = P.landmarks;
  const shape_space::DistanceResult d = shape_space::shape_distance(g, P.f1, P.f2, o);
  // the floor: the q-map distance at the exact answer, set by resampling f2 from its samples
  const sphere::GridSurfaceSource src(g, P.f2);
  const double floor = std::sqrt(registration::RegistrationEnergy(g, P.f1, src, 3)
                                     .energy(P.gamma_star_inverse(g.points()), P.O_star.transpose()));
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {90, 15, -15, -15};
  const Points other = qmap::normalise(g, synth::sample_grid(g, synth::creature(bent)));
  const double d_other = shape_space::shape_distance(g, P.f1, other, o).distance;
  WARN("d(f, O (f o gamma)) = " << d.distance << " (floor " << floor << "); d(f, bent f) = " << d_other);
  CHECK(d.distance <= 1.2 * floor);
  CHECK(d.distance <= 0.5 * d_other);
}

TEST_CASE("path straightening gives bitwise the same path on 1 and 2 threads", "[geodesic]") {
  const sphere::Grid g;
  const auto [f1, f2] = bent_knee_pair(g);
  geodesic::PathOptions o;
  o.levels = {{4, 4, 3, 40}, {4, 6, 1, 20}};
  const geodesic::PathResult a = test::with_threads(1, [&] { return geodesic::straighten(g, f1, f2, o); });
  const geodesic::PathResult b = test::with_threads(2, [&] { return geodesic::straighten(g, f1, f2, o); });
  REQUIRE(a.path.size() == b.path.size());
  for (size_t k = 0; k < a.path.size(); ++k) CHECK((a.path[k].array() == b.path[k].array()).all());
  CHECK(a.length == b.length);
}

TEST_CASE("a straightening stopped before its last level and finished later is straighten, bit for bit", "[geodesic]") {
  // what the symmetric distance does: both directions to the last level but one, then the chosen
  // one finished; it must be the straightening from scratch exactly (same offsets, same scales)
  const sphere::Grid g(24, 48);
  const auto [f1, f2] = bent_knee_pair(g);
  geodesic::PathOptions o;
  o.levels = {{4, 4, 3, 40}, {4, 6, 3, 30}, {4, 6, 1, 20}};
  const geodesic::PathResult whole = geodesic::straighten(g, f1, f2, o);
  const geodesic::PartialPath part = geodesic::straighten_partial(g, f1, f2, o);
  geodesic::PathOptions first_two = o;
  first_two.levels.pop_back();
  CHECK(part.length == geodesic::straighten_length(g, f1, f2, first_two));  // the length it is chosen by
  const geodesic::PathResult rest = geodesic::straighten_from(g, f1, f2, o, part);
  REQUIRE(rest.path.size() == whole.path.size());
  for (size_t k = 0; k < rest.path.size(); ++k) CHECK((rest.path[k].array() == whole.path[k].array()).all());
  CHECK(rest.length == whole.length);
  CHECK(rest.energy == whole.energy);
  CHECK(rest.iterations == whole.iterations);
  CHECK((rest.shoot_a.array() == whole.shoot_a.array()).all());
  // a start made with other levels is refused
  geodesic::PathOptions other = o;
  other.levels.push_back({4, 6, 1, 10});
  CHECK_THROWS_AS(geodesic::straighten_from(g, f1, f2, other, part), InvalidArgument);
  CHECK_THROWS_AS(geodesic::straighten_partial(g, f1, f2, geodesic::PathOptions{{{4, 4, 1, 10}}, 1e-6, true}), InvalidArgument);
}

TEST_CASE("a straightening advanced into its last level goes on from there", "[geodesic]") {
  // what the symmetric distance's choice does: both directions a few iterations into the last
  // level, then the chosen one finished (a fresh L-BFGS from the offsets reached)
  const sphere::Grid g(24, 48);
  const auto [f1, f2] = bent_knee_pair(g);
  geodesic::PathOptions o;
  o.levels = {{4, 4, 3, 40}, {4, 6, 3, 30}, {4, 6, 1, 60}};
  const geodesic::PathResult whole = geodesic::straighten(g, f1, f2, o);
  REQUIRE(whole.status == geodesic::PathStatus::Converged);
  const geodesic::PartialPath part = geodesic::straighten_partial(g, f1, f2, o);
  const geodesic::PartialPath ahead = geodesic::advance_partial(g, f1, f2, o, part, 3);
  // its length is the length after 3 iterations on the full grid, as a last level capped at 3
  // gives; the two differ only in their first step (the probe's is the Newton step of the coarse
  // level's final curvature, LBFGS++'s a step of unit length), measured 3e-4 apart; 1% would be
  // a probe that did not run its iterations on the last level
  geodesic::PathOptions capped = o;
  capped.levels.back().max_iterations = 3;
  const geodesic::PathResult three = geodesic::straighten(g, f1, f2, capped);
  REQUIRE(three.status == geodesic::PathStatus::MaxIterations);  // the last level needs more than 3 (else nothing is left to go on with)
  CHECK(std::abs(ahead.length - three.length) <= 0.01 * three.length);
  CHECK(std::abs(part.length - three.length) > 0.01 * three.length);  // the coarse levels' length would not pass
  CHECK(ahead.length > whole.length);  // not there yet after 3
  const geodesic::PathResult rest = geodesic::straighten_from(g, f1, f2, o, ahead);
  INFO("lengths: whole " << whole.length << ", after 3 iterations " << ahead.length << ", finished " << rest.length);
  // finished from there it reaches the uninterrupted run's length within the stopping rule's
  // tolerance (a length that moves by less than rel_tol over 5 iterations; measured 1e-5 here)
  constexpr double kRestartTol = 5 * geodesic::PathOptions{}.rel_tol;
  CHECK(std::abs(rest.length - whole.length) <= kRestartTol * whole.length);
  CHECK(rest.status == geodesic::PathStatus::Converged);
  CHECK(rest.iterations > three.iterations);
  // the iterations taken count against the level's cap: with a cap of 10, 3 advanced leave 7
  const int coarse_iterations = three.iterations - 3;
  REQUIRE(whole.iterations - coarse_iterations > 10);  // uncapped, the last level takes more than 10
  geodesic::PathOptions ten = o;
  ten.levels.back().max_iterations = 10;
  const geodesic::PathResult capped_rest = geodesic::straighten_from(g, f1, f2, ten, geodesic::advance_partial(g, f1, f2, ten, part, 3));
  CHECK(capped_rest.status == geodesic::PathStatus::MaxIterations);
  CHECK(capped_rest.iterations - coarse_iterations == 10);
  // advancing twice goes on from where the first stopped: 3 + 3 iterations, then the rest
  const geodesic::PartialPath twice = geodesic::advance_partial(g, f1, f2, o, ahead, 3);
  CHECK(twice.length < ahead.length);
  CHECK(std::abs(geodesic::straighten_from(g, f1, f2, o, twice).length - whole.length) <= kRestartTol * whole.length);
  // a level that converged while advancing is not run again: finishing it changes nothing
  const geodesic::PartialPath done = geodesic::advance_partial(g, f1, f2, o, part, 1000);
  const geodesic::PathResult same = geodesic::straighten_from(g, f1, f2, o, done);
  CHECK(same.length == done.length);
  CHECK(same.iterations == whole.iterations);
  CHECK(same.length == whole.length);  // one L-BFGS run over the level, as straighten's
  // refused: no iterations, a start that does not stop before these options' last level, a level
  // without iterations (LBFGS++ would read a cap of 0 as none)
  CHECK_THROWS_AS(geodesic::advance_partial(g, f1, f2, o, part, 0), InvalidArgument);
  geodesic::PathOptions none = o;
  none.levels.back().max_iterations = 0;
  CHECK_THROWS_AS(geodesic::straighten(g, f1, f2, none), InvalidArgument);
  geodesic::PathOptions other = o;
  other.levels.push_back({4, 6, 1, 10});
  CHECK_THROWS_AS(geodesic::advance_partial(g, f1, f2, other, part, 3), InvalidArgument);
}

TEST_CASE("the path energy's gradient agrees with central differences, in the pre-shape space and outside it",
          "[geodesic]") {
  // E is a smooth function of the offsets (away from |a| = 0): the central-difference error of
  // the directional derivative falls as eps^2, >= 30x per decade accepted (as for dQ), and is
  // below 1e-5 relative at eps = 1e-5 (a rough random direction makes the eps^2 term sizeable).
  const sphere::Grid g(24, 48);
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {70, 15, -15, -15};
  const Points f1 = qmap::normalise(g, synth::sample_grid(g, synth::creature()));
  const Points f2 = qmap::normalise(g, synth::sample_grid(g, synth::creature(bent)));
  const int T = 4, L = 4, nY = (L + 1) * (L + 1);
  for (bool pre : {true, false}) {
    // offsets, times, and in the pre-shape space the detail amplitudes (headers' layout)
    const int n = (T - 1) * (3 * nY + 1 + (pre ? 1 : 0));
    std::mt19937_64 rng(3);
    std::normal_distribution<double> nd;
    Eigen::VectorXd x(n), dir(n);
    for (int i = 0; i < n; ++i) {
      x[i] = 0.01 * nd(rng);
      dir[i] = nd(rng);
    }
    for (int k = 1; k < T; ++k) x[(T - 1) * 3 * nY + k - 1] = double(k) / T + 0.02 * nd(rng);
    if (pre)
      for (int k = 1; k < T; ++k) x[(T - 1) * (3 * nY + 1) + k - 1] = 1.0 + 0.1 * nd(rng);
    Eigen::VectorXd grad, dummy;
    std::vector<Points> path;
    const double e0 = geodesic::offset_energy(g, f1, f2, T, L, pre, x, grad, &path);
    const double an = grad.dot(dir);
    double prev = 0;
    for (double eps : {1e-3, 1e-4, 1e-5}) {
      const double fd = (geodesic::offset_energy(g, f1, f2, T, L, pre, x + eps * dir, dummy) -
                         geodesic::offset_energy(g, f1, f2, T, L, pre, x - eps * dir, dummy)) / (2 * eps);
      const double rel = std::abs(fd - an) / std::abs(an);
      INFO((pre ? "pre-shape" : "all surfaces") << " eps " << eps << ": E " << e0 << ", dE " << an << " vs " << fd << ", relative " << rel);
      if (prev > 0 && prev > 1e-11) CHECK(prev / rel > 30);
      prev = rel;
    }
    CHECK(prev < 1e-5);
    // the interior surfaces are pre-shapes in the pre-shape space (round-off: 1e-12)
    for (int k = 1; k < T; ++k) {
      const double area = qmap::surface_area(g, path[k]), c = qmap::centroid(g, path[k]).norm();
      if (pre) {
        CHECK(std::abs(area - 1) < 1e-12);
        CHECK(c < 1e-12);
      }
    }
  }
}

TEST_CASE("grids not divisible by 3 get coarse levels: the distance on 50 x 100 matches 51 x 102", "[geodesic][slow]") {
  // the same pair (a creature and the creature with one knee bent by 60 degrees) on three set-ups:
  // 51 x 102 (nested coarse grid 17 x 34), 50 x 100 (interpolated coarse grid 17 x 34) and
  // 50 x 100 with every level on the full grid (what 50 x 100 did before it had coarse levels).
  // One-way, so that all three keep the same direction (the symmetric mode's quick paths rank the
  // two directions of this pair differently on 17 x 34 and on 50 x 100: docs/geodesics.md)
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {60, 15, -15, -15};
  const auto sa = synth::creature(), sb = synth::creature(bent);
  auto distance = [&](const sphere::Grid& g, bool coarse) {
    shape_space::DistanceOptions o;
    o.symmetric = false;
    if (!coarse) {
      o.registration.coarse_factor = 1;
      for (auto& lv : o.path.levels) lv.coarse = 1;
    }
    return shape_space::shape_distance(g, qmap::normalise(g, synth::sample_grid(g, sa)),
                                       qmap::normalise(g, synth::sample_grid(g, sb)), o);
  };
  const sphere::Grid g51(51, 102), g50(50, 100);
  const auto d51 = distance(g51, true), d50 = distance(g50, true), d50_full = distance(g50, false);
  WARN("creature / knee 60, one-way: d = " << d51.distance << " on 51 x 102, " << d50.distance << " on 50 x 100 (coarse "
                                           << d50.registration.levels.front().n_theta << " x "
                                           << d50.registration.levels.front().n_phi << "), " << d50_full.distance
                                           << " on 50 x 100 without coarse levels");
  // the coarse levels really run on the coarse grid
  CHECK(d50.registration.levels.front().n_theta == 17);
  CHECK(d50.registration.levels.front().n_phi == 34);
  CHECK(d50.registration.levels.back().n_theta == 50);
  // On one grid the distance is set by the last, full-grid levels; the coarse ones only give them
  // a start. Measured: 0.1% apart (0.0147157 vs 0.0147314); kCoarseTol = 1% leaves room for a
  // different local minimum of the registration without letting a wrong coarse level pass.
  constexpr double kCoarseTol = 0.01;
  CHECK(std::abs(d50.distance - d50_full.distance) <= kCoarseTol * d50_full.distance);
  // Between the grids the distance itself moves: with every level on the full grid it is 0.01473 on
  // 50 x 100, 0.01521 on 51 x 102 and 0.01622 on 72 x 144 (the thin legs resolve better), 3% for a
  // 2% finer spacing; kGridTol = 5% is that spread plus the 1% above.
  constexpr double kGridTol = 0.05;
  CHECK(std::abs(d50.distance - d51.distance) <= kGridTol * d51.distance);
}

TEST_CASE("the symmetric distance keeps the direction whose finished path is shorter, where the coarse levels rank them the other way",
          "[geodesic][slow]") {
  // the creature and its 60-degree bent-knee copy on 51 x 102: the coarse levels (17 x 34) rank the
  // two directions the other way from the full grid (docs/geodesics.md, "Choosing the direction")
  const sphere::Grid g(51, 102);
  const auto [fa, fb] = bent_knee_pair(g);
  const shape_space::DistanceOptions o;
  REQUIRE(o.symmetric);
  REQUIRE(o.choice_iterations > 0);
  const auto forward = shape_space::register_for_distance(g, fa, fb, o);
  const auto backward = shape_space::register_for_distance(g, fb, fa, o);
  // the truth: both directions straightened to the end
  const double la = geodesic::straighten(g, fa, forward.registered, o.path).length;
  const double lb = geodesic::straighten(g, fb, backward.registered, o.path).length;
  const double shorter = std::min(la, lb);
  shape_space::DistanceOptions coarse = o;
  coarse.choice_iterations = 0;
  const auto by_coarse = shape_space::finish_distance(g, fa, fb, forward, backward, coarse);
  const auto r = shape_space::finish_distance(g, fa, fb, forward, backward, o);
  WARN("finished paths " << la << " (b onto a) and " << lb << " (a onto b); chosen on the coarse levels "
                         << by_coarse.distance << ", after " << o.choice_iterations << " iterations of the last level "
                         << r.distance << " (choice lengths " << r.choice_length << ", " << r.reverse_choice_length << ")");
  // the premise: on the coarse levels alone the longer direction is kept (measured 15% longer)
  CHECK(by_coarse.distance > 1.05 * shorter);
  // the shorter one is kept, finished to the stopping rule's tolerance after its restart
  constexpr double kRestartTol = 5 * geodesic::PathOptions{}.rel_tol;
  CHECK(std::abs(r.distance - shorter) <= kRestartTol * shorter);
  CHECK(r.flipped == (lb < la));
  // and it is still symmetric to the last bit
  const auto swapped = shape_space::finish_distance(g, fb, fa, backward, forward, o);
  CHECK(swapped.distance == r.distance);
  CHECK(swapped.flipped != r.flipped);
}

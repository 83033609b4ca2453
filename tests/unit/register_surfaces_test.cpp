// Registration: planted answers are recovered, landmarks stay fixed, the energy never increases,
// the map stays a diffeomorphism, the gradient matches finite differences, results do not depend
// on the thread count, bad input is refused.
#include <omp.h>

#include "atlas/core/threads.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "atlas/basis/tangent_basis.h"
#include "atlas/registration/constrained_basis.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/landmark_warp.h"
#include "atlas/sphere/sphere_map.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/sphere/grid_ops.h"
#include "planted.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::registration;
using namespace atlas::sphere;

namespace {
// Planted problem used by several tests (built once: the fine tabulation of gamma* costs seconds).
const test::Planted& planted() {
  static const test::Planted P = test::make_planted(sphere::Grid(), 0.5, 11);
  return P;
}

double mean_angle(const sphere::Grid& g, const Points& a, const Points& b) {
  double err = 0;
  for (int k = 0; k < g.size(); ++k) err += g.weights()[k] * sphere::angle_between(a.row(k), b.row(k));
  return err / g.weights().sum();
}
}  // namespace






TEST_CASE("planted registration problem (one shared setup)", "[registration][slow]") {
  SECTION("planted registration recovers gamma* and O* (grid source: down to the resampling floor)") {
    const test::Planted& P = planted();
    const sphere::Grid& g = P.grid;
    const GridSurfaceSource src(g, P.f2);
    const RegistrationResult r = register_surfaces(g, P.f1, src, P.landmarks);
    // the energy of the true answer on this discretisation (f2 is resampled from its grid samples)
    const double oracle = RegistrationEnergy(g, P.f1, src, 3).energy(P.gamma_star_inverse(g.points()), P.O_star.transpose());
    const double err = mean_angle(g, P.gamma_star(r.gamma), g.points());  // gamma* o gamma = id
    const double rot_err = (r.rotation - P.O_star.transpose()).cwiseAbs().maxCoeff();
    for (const auto& l : r.levels)
      UNSCOPED_INFO("L=" << l.degree << " grid " << l.n_theta << "x" << l.n_phi << " steps " << l.iterations << " E "
                         << l.energy_start << " -> " << l.energy_end << " (" << l.seconds << " s)");
    INFO("E " << r.initial_energy << " -> " << r.final_energy << " (oracle " << oracle << "), gamma error " << err
              << " rad, rotation error " << rot_err << ", " << r.seconds << " s");
    WARN("planted, grid source: E " << r.initial_energy << " -> " << r.final_energy << " = " << r.final_energy / r.initial_energy
                                    << " of the start; energy of the exact answer " << oracle << "; gamma error " << err
                                    << " rad; rotation error " << rot_err << "; " << r.seconds << " s");
    // the grid-sampled f2 has an energy floor (bilinear resampling + finite differences) far
    // above 1e-3 of the start: registration must reach it, not a fixed ratio
    CHECK(r.final_energy <= oracle);
    CHECK(err <= 0.02);
    CHECK(rot_err <= 1e-3);
    CHECK(r.min_jacobian > 0);
    CHECK(r.status == RegistrationStatus::Converged);
  }
  SECTION("planted registration with the closed-form source") {
    const test::Planted& P = planted();
    const sphere::Grid& g = P.grid;
    const FunctionSource src = P.exact_source();
    RegistrationOptions o;
    o.max_iterations = {60, 100, 300};
    o.rel_tol = 1e-8;
    const RegistrationResult r = register_surfaces(g, P.f1, src, P.landmarks, Points(), o);
    const double ratio = r.final_energy / r.initial_energy;
    const double err = mean_angle(g, P.gamma_star(r.gamma), g.points());
    const double rot_err = (r.rotation - P.O_star.transpose()).cwiseAbs().maxCoeff();
    WARN("planted, exact source: E ratio " << ratio << ", gamma error " << err << " rad, rotation error " << rot_err
                                           << ", " << r.iterations << " steps, " << r.seconds << " s");
    // measured 2.4e-3: the descent stalls where the discrete gradient's error (central-difference
    // Jacobian of the resampled surface) matches the true gradient; bound with margin
    CHECK(ratio <= 5e-3);
    CHECK(err <= 0.01);
    CHECK(rot_err <= 1e-3);
  }
  SECTION("landmarks stay fixed, energy never increases, the map stays a diffeomorphism") {
    const test::Planted& P = planted();
    const sphere::Grid& g = P.grid;
    const GridSurfaceSource src(g, P.f2);
    RegistrationOptions o;
    int steps = 0, level = -1;
    double last = 1e300, worst_lm = 0, worst_jac = 1e300, worst_increase = 0;
    o.on_step = [&](const RegistrationStep& s) {
      if (s.level != level) {
        level = s.level;
        last = 1e300;
      }
      worst_increase = std::max(worst_increase, s.energy - last);
      last = s.energy;
      const auto nodes = node_indices(*s.grid, P.landmarks);
      for (size_t k = 0; k < nodes.size(); ++k)
        worst_lm = std::max(worst_lm, (s.gamma->row(nodes[k]) - P.landmarks.row(k)).norm());
      worst_jac = std::min(worst_jac, min_jacobian(*s.grid, *s.gamma));
      ++steps;
      return true;
    };
    const RegistrationResult r = register_surfaces(g, P.f1, src, P.landmarks, Points(), o);
    INFO(steps << " steps; worst landmark drift " << worst_lm << "; smallest Jacobian " << worst_jac);
    CHECK(steps == r.iterations);
    CHECK(worst_lm <= 1e-10);
    CHECK(worst_increase <= 0.0);
    CHECK(worst_jac > 0.0);
    // and on the result
    const auto nodes = node_indices(g, P.landmarks);
    for (size_t k = 0; k < nodes.size(); ++k) CHECK((r.gamma.row(nodes[k]) - P.landmarks.row(k)).norm() <= 1e-10);
    for (int l = 0; l < r.energy.size(); ++l) CHECK(std::isfinite(r.energy[l]));
    // cancelling from the callback stops at once
    RegistrationOptions c;
    c.on_step = [](const RegistrationStep&) { return false; };
    CHECK(register_surfaces(g, P.f1, src, P.landmarks, Points(), c).status == RegistrationStatus::Cancelled);
  }
  SECTION("the gradient agrees with finite differences of E along basis directions") {
    // Central differences with eps = 1e-4 of the resampled energy against -2 c_i. The discrete
    // gradient linearises Q exactly but uses the central-difference Jacobian of the resampled
    // surface, while the energy moves its samples through bilinear cells: agreement within 15% of
    // the largest component is the discretisation level (measured worst: see INFO).
    const test::Planted& P = planted();
    const sphere::Grid& g = P.grid;
    const GridSurfaceSource src(g, P.f2);
    const RegistrationEnergy E(g, P.f1, src, 6);
    const basis::TangentBasis B(g, 6);
    std::mt19937_64 rng(5);
    // at the identity and at a partly registered map
    RegistrationOptions o;
    o.degrees = {3};
    o.max_iterations = {5};
    o.coarse_factor = 1;
    const RegistrationResult partial = register_surfaces(g, P.f1, src, P.landmarks, Points(), o);
    for (const Points* G : {&g.points(), &partial.gamma}) {
      const Rotation O = P.O_star.transpose();
      const Eigen::VectorXd c = E.gradient(*G, O, 6);
      const Eigen::VectorXd cc = E.gradient(*G, O, 6, GradientForm::Continuum);
      double worst = 0, worst_cont = 0;
      const double scale = 2 * c.cwiseAbs().maxCoeff();
      for (int t = 0; t < 12; ++t) {
        const int i = static_cast<int>(rng() % B.size());
        const double eps = 1e-4;
        const double fd = (E.energy(compose_exp(g, *G, B.field(i), eps), O) - E.energy(compose_exp(g, *G, B.field(i), -eps), O)) /
                          (2 * eps);
        worst = std::max(worst, std::abs(fd + 2 * c[i]) / scale);
        worst_cont = std::max(worst_cont, std::abs(fd + 2 * cc[i]) / scale);
      }
      INFO("worst mismatch, discrete gradient " << worst << ", continuum formula " << worst_cont);
      WARN("gradient vs finite differences: discrete " << worst << ", continuum (g - grad h) " << worst_cont
                                                       << " (relative to the largest component)");
      CHECK(worst < 0.15);
    }
  }
  SECTION("a floor above the answer's smallest cell: the descent slides along it and ends lower than where it was blocked") {
    // gamma*'s inverse compresses some cells to `answer`; a floor between it and 1 cannot be kept
    // by the answer, so the descent meets it. Stopping there (slide_on_floor = false) leaves the
    // rest of the map unregistered; sliding goes on along directions that keep the cells at the
    // floor and must end with a lower E, the floor kept, landmarks exact, E never increasing.
    const test::Planted& P = planted();
    const sphere::Grid& g = P.grid;
    const GridSurfaceSource src(g, P.f2);
    const double answer = min_jacobian(g, P.gamma_star_inverse(g.points()));
    RegistrationOptions o;
    o.min_jacobian = 0.5 * (1 + answer);
    RegistrationOptions stop = o;  // the default: stop at the first block
    o.slide_on_floor = true;
    CHECK(minimising_options().slide_on_floor);
    CHECK_FALSE(stop.slide_on_floor);
    int level = -1;
    double last = 1e300, worst_increase = 0;
    o.on_step = [&](const RegistrationStep& s) {
      if (s.level != level) last = 1e300;
      level = s.level;
      worst_increase = std::max(worst_increase, s.energy - last);
      last = s.energy;
      return true;
    };
    const RegistrationResult a = register_surfaces(g, P.f1, src, P.landmarks, Points(), o);
    const RegistrationResult b = register_surfaces(g, P.f1, src, P.landmarks, Points(), stop);
    int slid = 0, slid_b = 0;
    for (const auto& l : a.levels) slid += l.slid;
    for (const auto& l : b.levels) slid_b += l.slid;
    WARN("floor " << o.min_jacobian << " (answer's smallest cell ratio " << answer << "): sliding E " << a.final_energy << " ("
                  << slid << " of " << a.iterations << " steps turned), stopping at the floor E " << b.final_energy << " ("
                  << b.iterations << " steps)");
    CHECK(slid > 0);
    CHECK(slid_b == 0);
    CHECK(a.final_energy < b.final_energy);
    CHECK(a.min_jacobian > o.min_jacobian);
    CHECK(worst_increase <= 0.0);
    const auto nodes = node_indices(g, P.landmarks);
    for (size_t k = 0; k < nodes.size(); ++k) CHECK((a.gamma.row(nodes[k]) - P.landmarks.row(k)).norm() <= 1e-10);
    // the slide is serial code between parallel loops: the same map on 1 and 2 threads
    RegistrationOptions plain = o;
    plain.on_step = nullptr;
    const RegistrationResult a1 = test::with_threads(1, [&] { return register_surfaces(g, P.f1, src, P.landmarks, Points(), plain); });
    const RegistrationResult a2 = test::with_threads(2, [&] { return register_surfaces(g, P.f1, src, P.landmarks, Points(), plain); });
    CHECK((a1.gamma.array() == a2.gamma.array()).all());
    CHECK(a1.final_energy == a2.final_energy);
    CHECK(a1.final_energy == a.final_energy);
  }
  SECTION("results are bitwise identical for 1 and 2 threads") {
    const test::Planted& P = planted();
    const GridSurfaceSource src(P.grid, P.f2);
    RegistrationOptions o;
    o.max_iterations = {20, 20, 20};
    const RegistrationResult a = test::with_threads(1, [&] { return register_surfaces(P.grid, P.f1, src, P.landmarks, Points(), o); });
    const RegistrationResult b = test::with_threads(2, [&] { return register_surfaces(P.grid, P.f1, src, P.landmarks, Points(), o); });
    CHECK((a.gamma.array() == b.gamma.array()).all());
    CHECK((a.rotation.array() == b.rotation.array()).all());
    CHECK(a.final_energy == b.final_energy);
    CHECK(a.iterations == b.iterations);
  }
  SECTION("bad input gives a clear error") {
    const test::Planted& P = planted();
    const sphere::Grid& g = P.grid;
    const GridSurfaceSource src(g, P.f2);
    CHECK_THROWS_AS(register_surfaces(g, P.f1.topRows(100), src, P.landmarks), InvalidArgument);
    Points bad = P.f1;
    bad(10, 0) = std::nan("");
    CHECK_THROWS_AS(register_surfaces(g, bad, src, P.landmarks), NumericalError);
    CHECK_THROWS_AS(GridSurfaceSource(g, bad), NumericalError);
    Points off = P.landmarks;
    off.row(0) = (off.row(0) + Eigen::RowVector3d(0.01, 0, 0)).normalized();
    CHECK_THROWS_WITH(register_surfaces(g, P.f1, src, off), Catch::Contains("not at a grid node"));
    CHECK_THROWS_AS(register_surfaces(g, P.f1, src, P.landmarks, Points(5, 3)), InvalidArgument);
  }
}

TEST_CASE("unconstrained registration with the icosahedral search", "[registration]") {
  // f2 = f1 rotated in the parameter domain by an icosahedral rotation R and in space by O*:
  // the search must find R (E drops to the resampling floor at once) and the rest must converge.
  const sphere::Grid g;
  const auto shape = synth::creature();
  const Points f1 = qmap::normalise(g, synth::sample_grid(g, shape));
  const auto rots = icosahedral_rotations();
  REQUIRE(rots.size() == 60);
  const Rotation R = rots[17];
  const Rotation Os = Eigen::AngleAxisd(0.7, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  const synth::SyntheticShape& sh = shape;
  const FunctionSource src([&](const Points& s) {
    Points out(s.rows(), 3);
    for (int k = 0; k < s.rows(); ++k) out.row(k) = (Os * sh.f(R.transpose() * s.row(k).transpose())).transpose();
    // same normalisation as f1 (centroid 0 by symmetry of the grid is not guaranteed: re-use f1's)
    return out;
  });
  // normalise f2 consistently: shift/scale from the sampled f2
  const Points f2s = src.evaluate(g.points());
  qmap::Normalisation nz;
  qmap::normalise(g, f2s, &nz);
  const FunctionSource srcn([&](const Points& s) {
    return nz.apply(src.evaluate(s));
  });
  RegistrationOptions o;
  o.max_iterations = {20, 20, 20};
  const RegistrationResult r = register_surfaces(g, f1, srcn, Points(), Points(), o);
  INFO("search picked " << r.rotation_search_index << ", E " << r.initial_energy << " -> " << r.final_energy);
  CHECK(r.rotation_search_index >= 0);
  CHECK((rots[r.rotation_search_index] - R).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(r.final_energy <= r.initial_energy);
  CHECK(r.final_energy < 1e-3);
}

TEST_CASE("landmark layouts: spread, off the poles, on nodes, mirror-symmetric", "[registration]") {
  const sphere::Grid g;
  const std::vector<std::pair<int, int>> pairs = {{2, 3}, {4, 5}};
  const Points s = standard_layout(g, 6, pairs);
  CHECK_NOTHROW(node_indices(coarse_grid(g, 3), s));
  for (int k = 0; k < 6; ++k) CHECK(std::abs(s(k, 2)) <= std::cos(30 * M_PI / 180) + 1e-12);
  for (auto [a, b] : pairs) CHECK((mirror(s.row(a).transpose()) - s.row(b).transpose()).norm() < 1e-12);
  CHECK(std::abs(s(0, 1)) < 1e-12);
  CHECK(std::abs(s(1, 1)) < 1e-12);
  double dmin = 10;
  for (int a = 0; a < 6; ++a)
    for (int b = a + 1; b < 6; ++b) dmin = std::min(dmin, sphere::angle_between(s.row(a), s.row(b)));
  INFO("smallest angle between standard landmarks " << dmin);
  CHECK(dmin > 0.8);
  CHECK_THROWS_AS(standard_layout(g, 3, {{0, 0}}), InvalidArgument);
}

TEST_CASE("the landmark warp lands exactly and does not fold", "[registration]") {
  const sphere::Grid g;
  const auto shape = synth::creature();
  const Points S = layout_from_positions(g, shape.landmark_params, shape.mirror_pairs);
  const WarpResult w = warp_grid_map(g, S, shape.landmark_params);
  const auto nodes = node_indices(g, S);
  for (size_t k = 0; k < nodes.size(); ++k) CHECK((w.points.row(nodes[k]) - shape.landmark_params.row(k)).norm() == 0.0);
  CHECK(w.min_jacobian > 0);
  // a far warp (landmarks sent to a rotated configuration) refines K until no fold
  const Points far = qmap::rotate(Eigen::AngleAxisd(1.2, Vec3(0, 0, 1)).toRotationMatrix(), S);
  const WarpResult w2 = warp_grid_map(g, S, far);
  INFO("steps " << w2.steps << " min Jacobian " << w2.min_jacobian);
  CHECK(w2.min_jacobian > 0);
  CHECK_THROWS_AS(landmark_warp(g.points(), S.topRows(2), S.topRows(3)), InvalidArgument);
}

TEST_CASE("constrained basis: fields vanish at the landmarks and stay orthonormal", "[registration]") {
  const sphere::Grid g;
  const auto shape = synth::creature();
  const Points S = layout_from_positions(g, shape.landmark_params, shape.mirror_pairs);
  const ConstrainedBasis cb = constrained_basis(6, S);
  CHECK(cb.null_space.cols() == basis::tangent_basis_size(6) - 12);
  CHECK((cb.null_space.transpose() * cb.null_space - Eigen::MatrixXd::Identity(cb.null_space.cols(), cb.null_space.cols()))
            .cwiseAbs()
            .maxCoeff() < 1e-12);
  const Eigen::MatrixXd at = basis::tangent_fields_at(6, S) * cb.null_space;
  CHECK(at.cwiseAbs().maxCoeff() < 1e-12);
  CHECK_THROWS_AS(constrained_basis(1, S), NumericalError);  // 12 constraints, 6 fields
  Points close = S;
  close.row(1) = (S.row(0) + 1e-9 * Vec3(1, 0, 0).transpose()).normalized();
  CHECK_THROWS_AS(constrained_basis(6, close), NumericalError);
}


TEST_CASE("landmark registration on a grid not divisible by 3 uses its interpolated coarse grid", "[registration][slow]") {
  // 50 x 100: the landmarks are nodes of the grid, not of its coarse grid 17 x 34 (no grid nests in
  // it), so the coarse levels hold them through the constrained fields only; the last level pins them
  const test::Planted P = test::make_planted(sphere::Grid(50, 100), 0.5, 11);
  const sphere::Grid& g = P.grid;
  REQUIRE_THROWS(node_indices(level_grid(g, 3), P.landmarks));
  const GridSurfaceSource src(g, P.f2);
  const RegistrationResult r = register_surfaces(g, P.f1, src, P.landmarks);
  RegistrationOptions full;
  full.coarse_factor = 1;
  const RegistrationResult rf = register_surfaces(g, P.f1, src, P.landmarks, Points(), full);
  const double oracle = RegistrationEnergy(g, P.f1, src, 3).energy(P.gamma_star_inverse(g.points()), P.O_star.transpose());
  const double err = mean_angle(g, P.gamma_star(r.gamma), g.points());
  WARN("planted on 50 x 100: E " << r.initial_energy << " -> " << r.final_energy << " (every level on the full grid: "
                                 << rf.final_energy << "; exact answer " << oracle << "); gamma error " << err << " rad");
  REQUIRE(r.levels.size() == 3);
  CHECK(r.levels[0].n_theta == 17);
  CHECK(r.levels[0].n_phi == 34);
  CHECK(r.levels[2].n_theta == 50);
  // the landmarks land exactly on their standard positions (identity start: the positions themselves)
  for (int k : node_indices(g, P.landmarks)) CHECK((r.gamma.row(k) - g.points().row(k)).norm() == 0.0);
  // the same bounds as on the default grid (planted test above): down to the resampling floor
  CHECK(r.final_energy <= oracle);
  CHECK(err <= 0.02);
  CHECK(r.min_jacobian > 0);
}

TEST_CASE("warm starts keep the map a diffeomorphism and never raise E", "[registration]") {
  // Two creatures of different poses on the demo's grid (its coarse levels nest): the optimum
  // pushes the map's smallest cell ratio to the bound, the case a Karcher mean's warm-started log
  // maps meet on every iteration. Re-registering from the previous result must keep every map
  // above the bound (the coarse levels compose onto the full-grid map instead of re-sampling it)
  // and never return a higher E than the start (E is compared on the full grid; 1e-12 relative is
  // round-off).
  const sphere::Grid g(36, 72);
  // (with the map re-sampled to the coarse grid and back, this pair's first warm start folded:
  // smallest Jacobian 0.050 -> -0.075, E 0.0044 -> 0.0063)
  synth::CreatureOptions other;
  other.leg_length = 0.6;
  other.tail_length = 1.4;
  other.thickness = 1.4;
  other.neck_bend_deg = 60.0;
  const synth::SyntheticShape a = synth::creature(), b = synth::creature(other);
  const Points landmarks = sphere::layout_from_positions(g, a.landmark_params, a.mirror_pairs);
  const Points f1 = qmap::normalise(g, synth::sample_grid(g, a));
  const Points f2 = qmap::normalise(g, synth::sample_grid(g, b));
  const GridSurfaceSource src(g, f2);
  const RegistrationOptions o;
  RegistrationResult r = register_surfaces(g, f1, src, landmarks, Points(), o);
  const std::vector<int> nodes = node_indices(g, landmarks);
  for (int round = 0; round < 4; ++round) {
    INFO("round " << round << ": E " << r.final_energy << ", smallest Jacobian " << r.min_jacobian);
    CHECK(r.min_jacobian > o.min_jacobian);
    CHECK(min_jacobian(g, r.gamma) == r.min_jacobian);
    for (size_t k = 0; k < nodes.size(); ++k) CHECK((r.gamma.row(nodes[k]) - landmarks.row(k)).norm() <= 1e-12);
    const RegistrationResult next = register_surfaces(g, f1, src, landmarks, r.gamma, o);
    CHECK(next.final_energy <= r.final_energy * (1 + 1e-12));
    CHECK(next.final_energy <= next.initial_energy);
    // what the result reports of it: the fraction of the coarse increment kept is one of the
    // tried ones (or 0), and a restored start is the start itself, at its own energy
    INFO("coarse fraction " << next.coarse_fraction << ", start restored " << next.start_restored);
    const std::vector<double> fractions = {0.0, 0.125, 0.25, 0.5, 0.75, 0.9, 1.0};
    CHECK(std::find(fractions.begin(), fractions.end(), next.coarse_fraction) != fractions.end());
    if (next.start_restored) {
      CHECK(next.final_energy == next.initial_energy);
      CHECK((next.gamma - r.gamma).cwiseAbs().maxCoeff() == 0.0);
    }
    r = next;
  }
}

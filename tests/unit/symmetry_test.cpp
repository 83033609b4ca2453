// Symmetry analysis (shape_space/symmetry.h): the mirror image (an involution that keeps the
// landmarks at their standard positions and the orientation), the asymmetry score of a
// mirror-symmetric creature against one with a bent leg, the symmetrised midpoint, invariance
// under rotation and landmark-fixing re-parameterisation, the symmetric layout of the
// parameterisation, determinism on 1 and 2 threads, and the atlas workflow (stored results, the
// command).
#include <chrono>
#include <cstdio>
#include <fstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/param/symmetric_embedding.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/symmetry_workflow.h"
#include "atlas/registration/constrained_basis.h"
#include "atlas/shape_space/symmetry.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/sphere_map.h"
#include "atlas/synth/shapes.h"
#include "creature_files.h"
#include "planted.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
using shape_space::PreShape;

namespace {

// The grid of the synthetic tests: coarse enough to be fast, fine enough for the creature's legs
// (its coarse grid, factor 3, is 12 x 24).
const sphere::Grid kGrid(36, 72);

// Directions turned 20 degrees about the x axis: the creature's landmarks off the mirror plane.
Points tilted(const Points& p) {
  const Rotation Q = Eigen::AngleAxisd(20 * 3.14159265358979 / 180, Vec3::UnitX()).toRotationMatrix();
  return p * Q.transpose();
}

// A creature as a pre-shape on `grid` with its landmarks on the mirror-symmetric layout made from
// the unbent creature's landmark directions (sphere::layout_from_positions with its pairs), moved
// there by the landmark warp (shape_space::warp_to_layout).
PreShape creature(const sphere::Grid& grid, const synth::CreatureOptions& o = {}, bool symmetric_layout = true) {
  const auto shape = synth::creature(o);
  const Points base = synth::creature().landmark_params;
  const Points standard = symmetric_layout ? sphere::layout_from_positions(grid, base, shape.mirror_pairs)
                                           : sphere::layout_from_positions(grid, tilted(base));
  return shape_space::warp_to_layout(std::make_shared<const sphere::Grid>(grid), synth::sample_grid(grid, shape),
                                     shape.landmark_params, standard);
}

synth::CreatureOptions bent_leg() {
  synth::CreatureOptions o;
  o.leg_bend_deg = {60.0, 15.0, -15.0, -15.0};  // the front-left knee bent 45 degrees further
  return o;
}

// Signed volume enclosed by the grid triangulation of f (positive for outward normals).
double signed_volume(const sphere::Grid& g, const Points& f) {
  const Faces F = sphere::grid_triangulation(g);
  const Points V = sphere::grid_mesh_vertices(g, f);
  double vol = 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Vec3 a = V.row(F(t, 0)), b = V.row(F(t, 1)), c = V.row(F(t, 2));
    vol += a.cross(b).dot(c) / 6;
  }
  return vol;
}

const shape_space::MirrorPairs kPairs = synth::creature().mirror_pairs;

// The creature's mesh (icosphere level 3) parameterised on 24 x 48 as the first shape of a
// collection, with its pairs (so its layout is mirror-symmetric)
struct PairedCreature {
  synth::SyntheticShape shape = synth::creature();
  synth::SyntheticMesh sm = synth::sample_mesh(shape, 3);
  param::ParamOptions options = [this] {
    param::ParamOptions o;
    o.fidelity = false;
    o.mirror_pairs = shape.mirror_pairs;
    return o;
  }();
  param::ParamResult param = param::parameterise_shape(sm.mesh, sm.landmark_vertices, std::nullopt, sphere::Grid(24, 48), options);
};

// gamma on kGrid: the time-1 flow of a random field of the landmark-constrained basis of degree 4
// (it fixes the landmarks), scaled to coefficient norm 0.3
Points random_landmark_flow(const Points& landmarks, std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  const int L = 4;
  Eigen::VectorXd c(basis::tangent_basis_size(L));
  for (Eigen::Index i = 0; i < c.size(); ++i) c[i] = nd(rng);
  Eigen::VectorXd field = registration::constrained_basis(L, landmarks).projector * c;
  field *= 0.3 / field.norm();
  return test::flow(kGrid.points(), field, L);
}

}  // namespace

TEST_CASE("mirror permutation and symmetric layouts", "[symmetry]") {
  CHECK(shape_space::mirror_permutation(4, {{0, 3}}) == std::vector<int>{3, 1, 2, 0});
  CHECK_THROWS_AS(shape_space::mirror_permutation(3, {{0, 3}}), InvalidArgument);
  CHECK_THROWS_AS(shape_space::mirror_permutation(3, {{1, 1}}), InvalidArgument);
  CHECK_THROWS_AS(shape_space::mirror_permutation(3, {{0, 1}, {1, 2}}), InvalidArgument);
  const auto shape = synth::creature();
  CHECK(shape_space::is_mirror_symmetric(sphere::layout_from_positions(kGrid, shape.landmark_params, kPairs), kPairs));
  CHECK_FALSE(shape_space::is_mirror_symmetric(sphere::layout_from_positions(kGrid, tilted(shape.landmark_params)), kPairs));
  // the reflection of R^3 is one (det -1, an involution)
  CHECK(shape_space::reflection().determinant() == Approx(-1));
  CHECK((shape_space::reflection() * shape_space::reflection()).isIdentity(0));
}

TEST_CASE("the mirror image is an involution, keeps the landmarks at the standard positions and the orientation",
          "[symmetry]") {
  const PreShape f = creature(kGrid, bent_leg());
  bool resampled = true;
  const PreShape g = shape_space::mirror_image(f, kPairs, &resampled);
  CHECK_FALSE(resampled);  // the layout is mirror-symmetric: g is exact on the grid
  // g is another shape (the bent leg changed sides) ...
  CHECK(test::max_abs_diff(g.surface(), f.surface()) > 0.1);
  // ... and its mirror image is f again, to round-off (the renormalisation of g: 1e-15 relative)
  constexpr double kRoundOff = 1e-12;
  const PreShape gg = shape_space::mirror_image(g, kPairs);
  CHECK(test::max_abs_diff(gg.surface(), f.surface()) < kRoundOff);
  // landmark j of g is the reflection of landmark pi(j) of f, at the standard position s_j
  const auto pi = shape_space::mirror_permutation(6, kPairs);
  const Eigen::Matrix3d R = shape_space::reflection();
  for (int j = 0; j < 6; ++j) {
    const Vec3 gj = g.surface().row(g.landmark_nodes()[static_cast<size_t>(j)]).transpose();
    const Vec3 fj = f.surface().row(f.landmark_nodes()[static_cast<size_t>(pi[static_cast<size_t>(j)])]).transpose();
    CHECK((gj - R * fj).norm() < kRoundOff);
  }
  CHECK(test::max_abs_diff(g.landmarks(), f.landmarks()) == 0);
  // outward normals kept: the enclosed volume has the same (positive) sign and the same size
  // (not exactly equal: the mirror turns each quad's diagonal of grid_triangulation into the
  // other one; measured 1.2e-4 relative)
  const double vf = signed_volume(kGrid, f.surface()), vg = signed_volume(kGrid, g.surface());
  CHECK(vf > 0);
  constexpr double kDiagonalChoice = 1e-3;
  CHECK(vg == Approx(vf).epsilon(kDiagonalChoice));
}

TEST_CASE("a mirror-symmetric creature scores at most 1% of one with a bent leg, its midpoint at most 10%",
          "[symmetry][slow]") {
  const PreShape sym = creature(kGrid);
  const PreShape asym = creature(kGrid, bent_leg());
  const auto s = shape_space::symmetry_score(sym, kPairs);
  const auto a = shape_space::symmetry_score(asym, kPairs);
  INFO("symmetric " << s.asymmetry << ", bent leg " << a.asymmetry);
  CHECK(a.asymmetry > 0.01);  // measured 0.0188 (0.0193 without the symmetrising rounds)
  // acceptance (issue 15): the symmetric shape scores <= 1% of the asymmetric variant
  constexpr double kSymmetricFraction = 0.01;
  CHECK(s.asymmetry <= kSymmetricFraction * a.asymmetry);
  // the chord is a lower bound of the geodesic length
  CHECK(a.chord <= a.asymmetry * (1 + 1e-9));
  // the symmetrised shape (landmarks at the standard positions) is much more symmetric than its
  // input. Issue 15's bound: at most 10%. Measured 3.0% on this grid with the default two
  // symmetrising rounds (17% without them: the midpoint's own parameterisation then is not
  // mirror-symmetric, and registration recovers that only in part; docs/statistics.md)
  const PreShape mid(kGrid, a.symmetrised, asym.landmarks());
  const auto m = shape_space::symmetry_score(mid, kPairs);
  WARN("symmetric creature " << s.asymmetry << ", bent leg " << a.asymmetry << " (rounds " << a.rounds << ", scored round "
                               << a.scored_round << "), its symmetrised midpoint " << m.asymmetry << " ("
                               << m.asymmetry / a.asymmetry << " of its input)");
  REQUIRE(a.rounds == 2);
  constexpr double kMidpointFraction = 0.10;
  CHECK(m.asymmetry <= kMidpointFraction * a.asymmetry);
  // the rounds lower the registration energy (the registration reaches further) and here the score
  shape_space::SymmetryOptions none;
  none.symmetrise_rounds = 0;
  const auto plain = shape_space::symmetry_score(asym, kPairs, none);
  CHECK(plain.rounds == 0);
  {  // without rounds the score is the distance to the mirror image itself, bit for bit
    shape_space::DistanceOptions od = none.distance;
    od.landmarks = asym.landmarks();
    CHECK(plain.asymmetry ==
          shape_space::shape_distance(kGrid, asym.surface(), shape_space::mirror_image(asym, kPairs).surface(), od).distance);
  }
  CHECK(test::max_abs_diff(plain.parameterisation, kGrid.points()) == 0);
  CHECK(a.asymmetry < plain.asymmetry);  // measured 0.0188 against 0.0193
  REQUIRE(a.round_energies.size() == 3);
  CHECK(a.distance.registration.final_energy < a.round_energies[0]);  // measured 0.000318 against 0.000339
  // Psi fixes the landmarks and does not fold
  for (int k : asym.landmark_nodes()) CHECK((a.parameterisation.row(k) - kGrid.points().row(k)).norm() == 0);
  CHECK(sphere::min_jacobian(kGrid, a.parameterisation) > 0.05);
  // and the midpoint lies half-way from the scored copy f o Psi: d(f o Psi, mid) ~ asymmetry / 2
  // (the path is straightened, not exact: 10%)
  shape_space::DistanceOptions o;
  o.landmarks = asym.landmarks();
  o.symmetric = false;
  const PreShape scored = PreShape::normalised(kGrid, asym.source().evaluate(a.parameterisation), asym.landmarks());
  const double half = shape_space::shape_distance(kGrid, scored.surface(), a.symmetrised, o).distance;
  CHECK(half == Approx(a.asymmetry / 2).epsilon(0.10));
}

TEST_CASE("the asymmetry is invariant under rotation and landmark-fixing re-parameterisation", "[symmetry][slow]") {
  const PreShape f = creature(kGrid, bent_leg());
  // h = O (f o gamma): gamma the time-1 flow of a random field of the landmark-constrained basis
  // (it fixes the landmarks), O a random rotation
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd;
  const Points gamma = random_landmark_flow(f.landmarks(), rng);
  const Rotation O = Eigen::Quaterniond(nd(rng), nd(rng), nd(rng), nd(rng)).normalized().toRotationMatrix();
  const Points fg = sphere::GridSurfaceSource(kGrid, f.surface()).evaluate(gamma);
  const PreShape h = PreShape::normalised(kGrid, fg * O.transpose(), f.landmarks());
  CHECK(test::max_abs_diff(h.surface(), f.surface()) > 0.1);
  const double a = shape_space::symmetry_score(f, kPairs).asymmetry;
  const double b = shape_space::symmetry_score(h, kPairs).asymmetry;
  INFO("f " << a << ", rotated and re-parameterised " << b);
  // not exact: h is f o gamma resampled bilinearly on this coarse grid, and the registration of its
  // mirror image starts farther from the optimum. Measured 2.6% with the symmetrising rounds (12%
  // without them): 8%
  constexpr double kInvariance = 0.08;
  CHECK(b == Approx(a).epsilon(kInvariance));
}

TEST_CASE("a mirror-symmetric creature in a parameterisation that is not mirror-symmetric scores well below a bent one",
          "[symmetry][slow]") {
  // h = sym o gamma, gamma the time-1 flow of a random landmark-fixing field: the same symmetric
  // shape, but its mirror image is now a re-parameterised copy that registration has to undo
  const PreShape sym = creature(kGrid);
  std::mt19937_64 rng(11);
  const Points gamma = random_landmark_flow(sym.landmarks(), rng);
  const PreShape h = PreShape::normalised(kGrid, sphere::GridSurfaceSource(kGrid, sym.surface()).evaluate(gamma), sym.landmarks());
  const double bent = shape_space::symmetry_score(creature(kGrid, bent_leg()), kPairs).asymmetry;
  shape_space::SymmetryOptions none;
  none.symmetrise_rounds = 0;
  const double plain = shape_space::symmetry_score(h, kPairs, none).asymmetry;
  const auto r = shape_space::symmetry_score(h, kPairs);
  WARN("re-parameterised symmetric creature: " << r.asymmetry << " (" << plain << " without the rounds), bent leg " << bent);
  // the rounds take it down by a third (measured 0.0066 against 0.0101; more rounds or iterations:
  // 0.0066); it stays well below the bent-leg creature: measured 35%, bound 50%. Not ~0: h is
  // resampled bilinearly, and h o gamma^-1 (gamma undone exactly) itself scores 0.0088, so this is
  // the floor of the input (docs/statistics.md)
  CHECK(r.asymmetry < plain);
  constexpr double kReparameterisedFraction = 0.5;
  CHECK(r.asymmetry <= kReparameterisedFraction * bent);
}

TEST_CASE("without a mirror-symmetric layout the mirror image is resampled through the landmark warp", "[symmetry]") {
  const PreShape f = creature(kGrid, bent_leg(), false);
  bool resampled = false;
  const PreShape g = shape_space::mirror_image(f, kPairs, &resampled);
  CHECK(resampled);
  CHECK(test::max_abs_diff(g.landmarks(), f.landmarks()) == 0);
  CHECK(signed_volume(kGrid, g.surface()) > 0);
}

TEST_CASE("the parameterisation makes a mirror-symmetric layout when the landmarks have pairs", "[symmetry]") {
  const PairedCreature c;
  CHECK(shape_space::is_mirror_symmetric(c.param.targets, c.shape.mirror_pairs));
  CHECK(c.param.landmark_error < 1e-9);
  param::ParamOptions o = c.options;
  o.mirror_pairs = {{0, 9}};
  CHECK_THROWS_AS(param::parameterise_shape(c.sm.mesh, c.sm.landmark_vertices, std::nullopt, sphere::Grid(24, 48), o),
                  InvalidArgument);
}

TEST_CASE("the symmetrised embedding of a mirror-symmetric mesh is symmetric, fold-free and keeps the landmarks",
          "[symmetry]") {
  const PairedCreature c;
  const auto& shape = c.shape;
  const auto& sm = c.sm;
  const auto& p = c.param;
  REQUIRE(shape_space::is_mirror_symmetric(p.targets, shape.mirror_pairs));
  const auto r = param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets);
  INFO("mirror gap " << r.mirror_gap << ", mean chord " << r.asymmetry_before << " -> " << r.asymmetry_after << " in "
                     << r.steps << " steps (" << r.rejected << " rejected), " << r.seconds << " s");
  // the creature's mesh is mirror-symmetric (its vertices reflected lie on it to round-off) and
  // its embedding is not; the result is, to the tolerance, and has no tipped-over face
  CHECK(r.mirror_gap < 1e-9);
  CHECK(r.asymmetry_before > 0.01);
  CHECK(r.converged);
  CHECK(r.asymmetry_after <= param::SymmetrizeOptions{}.tolerance);
  CHECK(param::SphericalMesh(sm.mesh, r.embedding).flipped_triangles() == 0);
  for (size_t j = 0; j < sm.landmark_vertices.size(); ++j)
    CHECK((r.embedding.row(sm.landmark_vertices[j]) - p.targets.row(static_cast<Eigen::Index>(j))).norm() == 0);
  CHECK((r.embedding.rowwise().norm().array() - 1).abs().maxCoeff() < 1e-12);
  CHECK_FALSE(r.skipped);
  CHECK_FALSE(r.pulled);  // the steps converged: no pull
  CHECK(r.pull_sweeps == 0);
  {  // the pull: with no untangling budget the steps cannot start, and the pull alone must bring
    // the embedding most of the way (measured: mean chord 0.456 -> 0.0061 in 390 sweeps; the bound,
    // a twentieth, leaves a factor 4 for round-off and platform), still fold-free with the
    // landmarks on the layout; without it, the embedding stays as it was
    param::SymmetrizeOptions o;
    o.total_untangle_iterations = 0;
    const auto q = param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o);
    INFO("pull only: mean chord " << q.asymmetry_before << " -> " << q.asymmetry_pulled << " in " << q.pull_sweeps << " sweeps");
    CHECK(q.pulled);
    CHECK(q.pull_sweeps > 0);
    CHECK(q.steps == 0);
    CHECK(q.asymmetry_after == q.asymmetry_pulled);
    CHECK(q.asymmetry_after < 0.05 * q.asymmetry_before);
    CHECK(param::SphericalMesh(sm.mesh, q.embedding).flipped_triangles() == 0);
    for (size_t j = 0; j < sm.landmark_vertices.size(); ++j)
      CHECK((q.embedding.row(sm.landmark_vertices[j]) - p.targets.row(static_cast<Eigen::Index>(j))).norm() == 0);
    o.pull_sweeps = 0;
    const auto z = param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o);
    CHECK_FALSE(z.pulled);
    CHECK(z.asymmetry_after == z.asymmetry_before);
    // bad pull options
    for (auto bad : {+[](param::SymmetrizeOptions& b) { b.pull_weight = std::nan(""); },
                     +[](param::SymmetrizeOptions& b) { b.pull_sweeps = -1; },
                     +[](param::SymmetrizeOptions& b) { b.pull_window = 0; },
                     +[](param::SymmetrizeOptions& b) { b.pull_gain = 1; }}) {
      param::SymmetrizeOptions b;
      bad(b);
      CHECK_THROWS_AS(param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, b),
                      InvalidArgument);
    }
  }
  {  // max_mirror_gap, on the mesh stretched by 5% along each axis on that axis's positive side
    // (so not symmetric in any coordinate plane)
    mesh::TriMesh stretched = sm.mesh;
    for (Eigen::Index v = 0; v < stretched.V.rows(); ++v)
      for (int k = 0; k < 3; ++k)
        if (stretched.V(v, k) > 0) stretched.V(v, k) *= 1.05;
    param::SymmetrizeOptions o;
    o.max_steps = 0;  // the gap only
    const auto g = param::symmetrise_embedding(stretched, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o);
    INFO("stretched mesh: mirror gap " << g.mirror_gap);
    REQUIRE(g.mirror_gap > 1e-3);
    CHECK_FALSE(g.skipped);
    // a limit above the gap: made (no steps asked for, but the landmarks are carried to the layout)
    o.max_mirror_gap = 2 * g.mirror_gap;
    CHECK_FALSE(param::symmetrise_embedding(stretched, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o).skipped);
    {  // the pull only below its own gap limit (the steps given no budget, so they stop short)
      param::SymmetrizeOptions po;
      po.total_untangle_iterations = 0;
      po.pull_max_mirror_gap = g.mirror_gap / 2;
      const auto below = param::symmetrise_embedding(stretched, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, po);
      CHECK(below.pull_sweeps == 0);
      CHECK_FALSE(below.pulled);
      po.pull_max_mirror_gap = 2 * g.mirror_gap;
      const auto above = param::symmetrise_embedding(stretched, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, po);
      CHECK(above.pull_sweeps > 0);
      po.pull_max_mirror_gap = -1;
      CHECK_THROWS_AS(param::symmetrise_embedding(stretched, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, po),
                      InvalidArgument);
    }
    // below it: skipped after the closest points, the input returned as it was
    o.max_steps = param::SymmetrizeOptions{}.max_steps;
    o.max_mirror_gap = g.mirror_gap / 2;
    const auto s = param::symmetrise_embedding(stretched, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o);
    CHECK(s.skipped);
    CHECK(s.mirror_gap == g.mirror_gap);
    CHECK(s.steps == 0);
    CHECK(s.untangle_iterations == 0);
    CHECK(test::max_abs_diff(s.embedding, p.embedding) == 0);
    o.max_mirror_gap = -1;
    CHECK_THROWS_AS(param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o),
                    InvalidArgument);
    o.max_mirror_gap = std::nan("");
    CHECK_THROWS_AS(param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, p.targets, o),
                    InvalidArgument);
  }
  // bad input
  CHECK_THROWS_AS(param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, {}, p.targets), InvalidArgument);
  CHECK_THROWS_AS(param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, {{0, 9}}, p.targets), InvalidArgument);
  CHECK_THROWS_AS(param::symmetrise_embedding(sm.mesh, p.embedding.topRows(10), sm.landmark_vertices, shape.mirror_pairs, p.targets),
                  InvalidArgument);
  Points turned = p.targets;  // a layout that is not mirror-symmetric
  turned.row(0) = Vec3(turned.row(0).transpose() + Vec3(0.01, 0.02, 0)).normalized().transpose();
  CHECK_THROWS_WITH(param::symmetrise_embedding(sm.mesh, p.embedding, sm.landmark_vertices, shape.mirror_pairs, turned),
                    Catch::Contains("not mirror-symmetric"));
}

TEST_CASE("atlas symmetry: scores stored as /symmetry/ID with the symmetrised shape, the command's options and errors",
          "[symmetry][slow]") {
  const std::string dir = test::output_dir("symmetry_atlas");
  const std::string atlas = dir + "/a.h5";
  std::vector<pipeline::AddItem> items;
  for (int i = 0; i < 2; ++i) {
    synth::CreatureOptions o;
    o.leg_bend_deg = {15.0 + 60 * i, 15, -15.0 + 60 * i, -15};  // c1: both left legs bent 60 degrees further
    const std::string name = "c" + std::to_string(i);
    items.push_back(test::write_creature_files(dir, name, o, 4, "creature", name));
  }
  io::AtlasWriter::create(atlas, sphere::Grid(36, 72));
  REQUIRE(pipeline::add_shapes(atlas, items).added == 2);
  {
    const io::AtlasReader r(atlas);
    const auto st = r.standard_landmarks();
    REQUIRE(st);
    CHECK(shape_space::is_mirror_symmetric(st->positions, st->mirror_pairs));
  }
  const auto runs = pipeline::symmetry_in_atlas(atlas, {}, {}, true);
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].name == "c0");
  CHECK(runs[1].name == "c1");
  INFO("c0 " << runs[0].result.asymmetry << ", c1 " << runs[1].result.asymmetry);
  CHECK_FALSE(runs[0].result.resampled);
  // through its mesh: the stored embedding of the symmetric creature is not mirror-symmetric, so
  // on it registration recovers the mirror's re-parameterisation only in part (measured 0.043
  // against 0.094 for the bent one; docs/statistics.md, "Symmetry"). On the mesh's symmetrised
  // embedding (param/symmetric_embedding.h) the symmetric creature scores ~0 and is kept, and the
  // issue's 1% bound holds through meshes too
  WARN("through meshes: symmetric creature " << runs[0].result.asymmetry << " (symmetrised embedding "
                                             << runs[0].symmetric_embedding << ", its mean chord " << runs[0].embedding_asymmetry
                                             << ", " << runs[0].embedding_seconds << " s), bent " << runs[1].result.asymmetry
                                             << " (" << runs[1].symmetric_embedding << ")");
  CHECK(runs[0].symmetric_embedding);
  CHECK(runs[0].embedding_asymmetry <= param::SymmetrizeOptions{}.tolerance);
  // the mirror gaps: round-off for the symmetric creature; the bent one's left legs, bent 60
  // degrees further, put its reflected vertices off its mesh (measured 0.0115 of the diagonal)
  WARN("mirror gaps: symmetric " << runs[0].mirror_gap << ", bent " << runs[1].mirror_gap);
  CHECK(runs[0].mirror_gap < 1e-9);
  CHECK(runs[1].mirror_gap > 0.005);
  constexpr double kSymmetricFraction = 0.01;
  CHECK(runs[0].result.asymmetry <= kSymmetricFraction * runs[1].result.asymmetry);
  {  // the stored parameterisation alone (as before the symmetric embedding). No order between
     // the two is checked here: on an embedding that is not mirror-symmetric the score has a floor,
     // the part of the mirror's re-parameterisation the registration cannot recover, and on these
     // meshes that floor (0.028-0.050 for the symmetric creature, depending on how the embedding
     // happens to come out) is as large as the bent creature's asymmetry (0.043-0.094 on the
     // stored embedding, 0.044 on a symmetrised one). That is why the symmetrised embedding exists; the
     // order on a controlled non-symmetric parameterisation is the test "a mirror-symmetric
     // creature in a parameterisation that is not mirror-symmetric scores well below a bent one".
    pipeline::SymmetryRun plain;
    plain.symmetric_embedding = false;
    const auto p = pipeline::symmetry_in_atlas(atlas, {}, {}, false, {}, plain);
    REQUIRE(p.size() == 2);
    CHECK_FALSE(p[0].symmetric_embedding);
    CHECK(p[0].embedding_asymmetry == -1);
    WARN("on the stored embeddings: symmetric creature " << p[0].result.asymmetry << ", bent " << p[1].result.asymmetry);
    // the kept score is the shorter of the two
    for (size_t i = 0; i < 2; ++i) CHECK(runs[i].result.asymmetry <= p[i].result.asymmetry);
  }
  {  // a mirror gap limit between the two: the bent creature keeps its stored embedding's score
    pipeline::SymmetryRun gated;
    gated.symmetrize.max_mirror_gap = runs[1].mirror_gap / 2;
    const auto p = pipeline::symmetry_in_atlas(atlas, {"s000002"}, {}, false, {}, gated);
    REQUIRE(p.size() == 1);
    CHECK(p[0].mirror_gap == runs[1].mirror_gap);
    CHECK_FALSE(p[0].symmetric_embedding);
    CHECK(p[0].embedding_asymmetry == -1);
    const auto plain = pipeline::symmetry_in_atlas(atlas, {"s000002"}, {}, false, {}, [] {
      pipeline::SymmetryRun r;
      r.symmetric_embedding = false;
      return r;
    }());
    CHECK(p[0].result.asymmetry == plain[0].result.asymmetry);
  }
  {
    const io::AtlasReader r(atlas);
    CHECK(r.symmetry_ids() == std::vector<std::string>{"s000001", "s000002"});
    const auto rec = r.symmetry("s000002");
    CHECK(rec.asymmetry == runs[1].result.asymmetry);
    CHECK(test::max_abs_diff(rec.symmetrised, runs[1].result.symmetrised) == 0);
    CHECK_THAT(rec.options_json, Catch::Contains("\"mirror_pairs\": 2"));
    CHECK(r.summary().symmetries == 2);
    CHECK_THROWS_WITH(r.symmetry("s000009"), Catch::Contains("no symmetry analysis"));
  }
  CHECK(io::check_atlas(atlas).ok());
  // the shapes run side by side: the same scores on one thread
  // and on one thread every shape's long stages are reported before it finishes
  std::vector<std::string> events;
  const auto serial = test::with_threads(1, [&] {
    return pipeline::symmetry_in_atlas(atlas, {}, {}, false, [&](const pipeline::SymmetryProgress& p) {
      events.push_back(p.last->id + " " + std::to_string(p.done) + "/" + std::to_string(p.total) +
                       (p.stage.empty() ? "" : " " + p.stage));
    });
  });
  REQUIRE(serial.size() == 2);
  for (size_t i = 0; i < 2; ++i) CHECK(serial[i].result.asymmetry == runs[i].result.asymmetry);
  CHECK(events == std::vector<std::string>{"s000001 0/2 symmetric embedding", "s000001 0/2 score on the symmetric embedding",
                                           "s000001 1/2", "s000002 1/2 symmetric embedding",
                                           "s000002 1/2 score on the symmetric embedding", "s000002 2/2", "s000002 2/2"});
  // the command: usage errors exit 2, a missing shape 1, a run 0 with its exports
  const std::string exe = test::atlas_program();
  CHECK(test::run_process(exe, {"symmetry", atlas}).status == 2);
  CHECK(test::run_process(exe, {"symmetry", atlas, "c0", "--all"}).status == 2);
  const auto missing = test::run_process(exe, {"symmetry", atlas, "nobody"});
  CHECK(missing.status == 1);
  CHECK_THAT(missing.output, Catch::Contains("no shape with id or name 'nobody'"));
  const auto ok = test::run_process(exe, {"symmetry", atlas, "c1", "--json", "--export", dir + "/out"});
  REQUIRE(ok.status == 0);
  CHECK_THAT(ok.output, Catch::Contains("\"asymmetry\""));
  CHECK_THAT(ok.output, Catch::Contains("\"rounds\": 2"));
  CHECK(std::filesystem::exists(dir + "/out/s000002_symmetrised.ply"));
  // --rounds: 0 scores the shape as parameterised (the library's score without rounds, to the
  // printed digits)
  const auto r0 = test::run_process(exe, {"symmetry", atlas, "c1", "--json", "--rounds", "0"});
  REQUIRE(r0.status == 0);
  CHECK_THAT(r0.output, Catch::Contains("\"rounds\": 0"));
  shape_space::SymmetryOptions none;
  none.symmetrise_rounds = 0;
  const auto lib0 = pipeline::symmetry_in_atlas(atlas, {"s000002"}, none, false);
  char printed[64];
  std::snprintf(printed, sizeof printed, "%.6f", lib0[0].result.asymmetry);
  CHECK_THAT(r0.output, Catch::Contains(std::string("\"asymmetry\": ") + std::string(printed).substr(0, 6)));
  // --plain-embedding: the stored parameterisation only
  const auto pe = test::run_process(exe, {"symmetry", atlas, "c0", "--json", "--plain-embedding"});
  REQUIRE(pe.status == 0);
  CHECK_THAT(pe.output, Catch::Contains("\"symmetric_embedding\": false"));
  // without it the symmetric creature is scored on its symmetrised embedding (kept: 1e-15 above)
  const auto se = test::run_process(exe, {"symmetry", atlas, "c0", "--json"});
  REQUIRE(se.status == 0);
  CHECK_THAT(se.output, Catch::Contains("\"symmetric_embedding\": true"));
  // --max-mirror-gap: below c1's gap its mesh is not re-embedded
  const auto gated = test::run_process(exe, {"symmetry", atlas, "c1", "--json", "--max-mirror-gap", "0.001"});
  REQUIRE(gated.status == 0);
  CHECK_THAT(gated.output, Catch::Contains("\"symmetric_embedding\": false"));
  CHECK_THAT(gated.output, Catch::Contains("\"embedding_asymmetry\": -1"));
  CHECK_THAT(gated.output, Catch::Contains("\"mirror_gap\": 0.01"));
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--max-mirror-gap", "-1"}).status == 2);
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--max-mirror-gap", "nan"}).status == 2);
  // --symmetrise-iterations: the symmetric embedding's budget. With none left after its first
  // untangled step (and no pull) the bent creature's embedding stops further from symmetric than
  // with the default budget; the budget (and the pull's sweeps) is stored with the options when
  // it is not the default
  auto embedding_asymmetry = [](const std::string& out) {
    const std::string key = "\"embedding_asymmetry\": ";
    const size_t at = out.find(key);
    return at == std::string::npos ? -2.0 : std::stod(out.substr(at + key.size()));
  };
  const auto small =
      test::run_process(exe, {"symmetry", atlas, "c1", "--json", "--store", "--symmetrise-iterations", "0", "--pull-sweeps", "0"});
  REQUIRE(small.status == 0);
  INFO("embedding asymmetry: default budget " << embedding_asymmetry(ok.output) << ", none " << embedding_asymmetry(small.output));
  CHECK(embedding_asymmetry(small.output) > embedding_asymmetry(ok.output));
  CHECK(embedding_asymmetry(ok.output) >= 0);
  CHECK_THAT(io::AtlasReader(atlas).symmetry("s000002").options_json, Catch::Contains("\"symmetrise_iterations\": 0"));
  CHECK_THAT(io::AtlasReader(atlas).symmetry("s000002").options_json, Catch::Contains("\"pull_sweeps\": 0"));
  // the symmetric creature (mirror gap 0, below the pull's limit; the bent one's is above it) with
  // the budget spent: no steps, and the pull alone gets far closer to symmetric than nothing
  // (measured: mean chord 0.49 -> 0.013; the bound, a tenth, leaves a factor 3.7)
  const auto none0 =
      test::run_process(exe, {"symmetry", atlas, "c0", "--json", "--symmetrise-iterations", "0", "--pull-sweeps", "0"});
  const auto pull_only = test::run_process(exe, {"symmetry", atlas, "c0", "--json", "--symmetrise-iterations", "0"});
  REQUIRE(none0.status == 0);
  REQUIRE(pull_only.status == 0);
  INFO("c0 embedding asymmetry: nothing " << embedding_asymmetry(none0.output) << ", the pull alone "
                                          << embedding_asymmetry(pull_only.output));
  CHECK(embedding_asymmetry(pull_only.output) >= 0);
  CHECK(embedding_asymmetry(pull_only.output) < 0.1 * embedding_asymmetry(none0.output));
  {  // the library refuses bad symmetric-embedding options before any work (a failing embedding
     // would only leave the stored score standing, so they would pass unnoticed), storing nothing
    const std::string before = io::AtlasReader(atlas).symmetry("s000002").options_json;
    for (auto bad : {+[](param::SymmetrizeOptions& b) { b.pull_sweeps = -1; },
                     +[](param::SymmetrizeOptions& b) { b.total_untangle_iterations = -1; },
                     +[](param::SymmetrizeOptions& b) { b.max_mirror_gap = std::nan(""); },
                     +[](param::SymmetrizeOptions& b) { b.first_step = 0.7; }}) {
      pipeline::SymmetryRun bad_run;
      bad(bad_run.symmetrize);
      CHECK_THROWS_AS(pipeline::symmetry_in_atlas(atlas, {"s000002"}, {}, true, {}, bad_run), InvalidArgument);
    }
    CHECK(io::AtlasReader(atlas).symmetry("s000002").options_json == before);
    CHECK_NOTHROW(param::check_symmetrize_options(param::SymmetrizeOptions{}));
    pipeline::SymmetryRun unused;  // without the symmetric embedding its options are not used, nor checked
    unused.symmetric_embedding = false;
    unused.symmetrize.pull_sweeps = -1;
    CHECK(pipeline::symmetry_in_atlas(atlas, {"s000002"}, {}, false, {}, unused).size() == 1);
    CHECK_THROWS_WITH(param::check_symmetrize_options([] {
                        param::SymmetrizeOptions b;
                        b.pull_sweeps = -3;
                        return b;
                      }()),
                      Catch::Contains("pull_sweeps must be 0 to 1000000, not -3"));
    // the upper limits the command and the Python binding take are the library's own
    CHECK_THROWS_WITH(param::check_symmetrize_options([] {
                        param::SymmetrizeOptions b;
                        b.total_untangle_iterations = param::kMaxUntangleBudget + 1;
                        return b;
                      }()),
                      Catch::Contains("total_untangle_iterations) must be 0 to 100000000, not 100000001"));
    CHECK_THROWS_WITH(param::check_symmetrize_options([] {
                        param::SymmetrizeOptions b;
                        b.pull_sweeps = param::kMaxPullSweeps + 1;
                        return b;
                      }()),
                      Catch::Contains("pull_sweeps must be 0 to 1000000, not 1000001"));
    CHECK_NOTHROW(param::check_symmetrize_options([] {
      param::SymmetrizeOptions b;
      b.total_untangle_iterations = param::kMaxUntangleBudget;
      b.pull_sweeps = param::kMaxPullSweeps;
      return b;
    }()));
  }
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--pull-sweeps", "-1"}).status == 2);
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--symmetrise-iterations", "-1"}).status == 2);
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--rounds", "-1"}).status == 2);
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--rounds", "x"}).status == 2);
  {
    const io::AtlasReader r(atlas);
    CHECK_THAT(r.symmetry("s000002").options_json, Catch::Contains("\"symmetrise_rounds\": 2"));
  }
  CHECK(test::run_process(exe, {"symmetry", atlas, "c1", "--export", dir + "/out"}).status == 1);  // exists, no --force
}


TEST_CASE("the symmetry score is bitwise the same on 1 and 2 threads", "[symmetry]") {
  const sphere::Grid g(24, 48);
  const PreShape f = creature(g, bent_leg());
  shape_space::SymmetryOptions o;
  o.distance.path.levels = {{4, 4, 3, 40}, {4, 4, 1, 20}};
  const auto a = test::with_threads(1, [&] { return shape_space::symmetry_score(f, kPairs, o); });
  const auto b = test::with_threads(2, [&] { return shape_space::symmetry_score(f, kPairs, o); });
  CHECK(a.asymmetry == b.asymmetry);
  CHECK(test::max_abs_diff(a.symmetrised, b.symmetrised) == 0);
}

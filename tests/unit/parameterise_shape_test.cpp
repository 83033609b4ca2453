// From mesh to grid surface: landmarks exactly on their targets, no flipped face, faithful
// resampling, and the planted correspondence between two poses recovered through registration.
#include "atlas/core/error.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/synth/shapes.h"
#include "far_landmarks.h"
#include "param_pair.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("landmarks land exactly on given targets and on their own layout", "[param][prepare]") {
  const sphere::Grid g;
  const auto shape = synth::creature();
  const auto sm = synth::sample_mesh(shape, 4);  // 2.6k vertices
  // targets: the creature's own landmark directions, i.e. a layout compatible with its arrangement
  const Points targets = sphere::layout_from_positions(g, shape.landmark_params);
  const auto r = param::parameterise_shape(sm.mesh, sm.landmark_vertices, targets, g);
  INFO("distortion " << r.distortion.mean_abs_log << ", fidelity " << r.fidelity.mean << " / " << r.fidelity.p95
                     << ", largest landmark move " << r.max_landmark_move);
  CHECK(r.distortion.flipped == 0);
  // the tolerance: landmarks on their standard positions to 1e-10
  CHECK(r.landmark_error < 1e-10);
  CHECK(r.fidelity.mean < 5e-3);
  CHECK(r.fidelity.p95 < 2e-2);
  CHECK(r.samples.rows() == g.size());
  // without targets the layout is chosen from the embedding: still exact, on coarse-grid nodes
  const auto own = param::parameterise_shape(sm.mesh, sm.landmark_vertices, std::nullopt, g);
  CHECK(own.landmark_error < 1e-10);
  CHECK(own.distortion.flipped == 0);
  CHECK_NOTHROW(sphere::node_indices(sphere::coarse_grid(g, 3), own.targets));
}

TEST_CASE("two poses parameterised onto one layout register to the planted correspondence", "[param][prepare]") {
  // the same creature in two poses: mesh vertex k of one corresponds to vertex k of the other
  // (both are the icosphere mapped by f), so after parameterisation + registration, the point
  // of B matched to the grid node where A has vertex k must be near B's vertex k
  const sphere::Grid g(36, 72);
  synth::CreatureOptions oa, ob;
  ob.leg_bend_deg = {40.0, 15.0, -15.0, -40.0};
  const auto A = synth::sample_mesh(synth::creature(oa), 4), B = synth::sample_mesh(synth::creature(ob), 4);
  const auto pp = test::parameterise_and_register(g, A.mesh, A.landmark_vertices, B.mesh, B.landmark_vertices);
  const auto &ra = pp.a.param, &rb = pp.b.param;
  const auto& reg = pp.reg;
  REQUIRE(ra.distortion.flipped == 0);
  REQUIRE(rb.distortion.flipped == 0);
  // correspondence error at the mesh vertices nearest to every 10th grid node: the mesh vertex
  // of A found there, and where the registered B puts that node
  const param::SphericalMesh sb(B.mesh, rb.embedding);
  double err = 0, err_id = 0;
  int count = 0;
  const double diag = mesh::bbox_diagonal(B.mesh);
  for (int i = 0; i < g.size(); i += 10) {
    Eigen::Index v;
    (ra.embedding.rowwise() - g.points().row(i)).rowwise().squaredNorm().minCoeff(&v);
    // the node's image in B: gamma(node), evaluated on B's mesh
    const Points q = reg.gamma.row(i);
    const Vec3 pb = sb.evaluate(q).row(0).transpose();
    err += (pb - Vec3(B.mesh.V.row(v))).norm() / diag;
    err_id += (sb.evaluate(g.points().row(i)).row(0).transpose() - Vec3(B.mesh.V.row(v))).norm() / diag;
    ++count;
  }
  err /= count;
  err_id /= count;
  INFO("mean correspondence error " << err << " of the diagonal (" << err_id << " from the parameterisations alone); E " << reg.initial_energy << " -> " << reg.final_energy);
  CHECK(reg.final_energy < reg.initial_energy);
  // a grid cell at 36 x 72 is ~2% of the diagonal on this shape; correspondence within 2.2% on
  // average means the limbs were matched to the right limbs and most nodes to the right cell
  CHECK(err < 0.022);
  // registration must do a large part of the work. Measured with three embedding starts (the
  // default): 0.0181 against 0.0253 from the parameterisations alone (ratio 0.71); before the
  // embedding's area term was a product instead of pow (its last bits, another embedding) 0.0207
  // against 0.0356 (0.58), when these bounds were 0.7 and 0.025; with one start 0.029 against
  // 0.071 (0.41), when they were 0.5 and 0.03. The better the embeddings, the less registration
  // has left to recover, so the ratio's bound follows the absolute one, which only tightened
  CHECK(err < 0.75 * err_id);
}

TEST_CASE("parameterise_shape refuses bad landmark input", "[param][prepare]") {
  const sphere::Grid g(24, 48);
  const auto sm = synth::sample_mesh(synth::creature(), 2);
  CHECK_THROWS_AS(param::parameterise_shape(sm.mesh, {0, 1, 90000}, std::nullopt, g), InvalidArgument);
  CHECK_THROWS_AS(param::parameterise_shape(sm.mesh, sm.landmark_vertices, Points::Zero(2, 3), g), InvalidArgument);
}

// Landmarks sent far from where the embedding puts them: the layout of the shape's own landmarks,
// permuted cyclically (every landmark goes to another's place, the hardest arrangement for a warp),
// on an ellipsoid. The default path (staged warp, the landmark flow as fallback), the flow alone and
// the last resort (the flow applied to a level of the unconstrained embedding, then untangling) must all end with
// every landmark exactly on its target and no flipped face.
TEST_CASE("landmarks sent to permuted targets land exactly, without flips", "[param][prepare][flow]") {
  const sphere::Grid g;
  const auto sm = synth::sample_mesh(synth::ellipsoid(1.0, 0.7, 0.4), 3);  // 642 vertices
  const std::vector<int> lm = test::farthest_point_landmarks(sm.mesh, 6);
  const auto own = param::parameterise_shape(sm.mesh, lm, std::nullopt, g);
  REQUIRE(own.distortion.flipped == 0);
  Points perm(6, 3);
  for (int k = 0; k < 6; ++k) perm.row(k) = own.targets.row((k + 1) % 6);
  for (int path : {0, 1, 2}) {
    param::ParamOptions po;
    po.embed.force_flow = path == 1;
    po.embed.force_untangle = path == 2;
    const auto r = param::parameterise_shape(sm.mesh, lm, perm, g, po);
    INFO((path == 0 ? "default path" : path == 1 ? "flow only" : "flow on a level, then untangling")
         << ": largest move " << r.max_landmark_move << ", flow legs " << r.embed_stats.flow_legs
         << ", faces untangled " << r.embed_stats.untangled_faces << ", mean |log area| " << r.distortion.mean_abs_log);
    CHECK(r.distortion.flipped == 0);
    CHECK(r.landmark_error < 1e-12);  // set exactly, then held
    if (path > 0) CHECK(r.embed_stats.flow_legs >= 6);
    CHECK(r.embed_stats.untangle_path == (path == 2 ? 1 : 0));  // the forced path ran (and only then)
    // distortion is reported, not bounded by the method; on this mesh it stays moderate
    // (measured: see INFO); the bound catches a flow that crushes the mesh
    CHECK(r.distortion.mean_abs_log < 1.0);
  }
}

TEST_CASE("coincident landmarks or targets are refused with a clear error", "[param][prepare][flow]") {
  const sphere::Grid g;
  const auto sm = synth::sample_mesh(synth::ellipsoid(1.0, 0.7, 0.4), 2);
  const std::vector<int> lm = {0, 5, 9};
  Points t(3, 3);
  t << 1, 0, 0, 0, 1, 0, 1, 0, 0;
  CHECK_THROWS_AS(param::parameterise_shape(sm.mesh, lm, t, g), InvalidArgument);
  CHECK_THROWS_WITH(param::parameterise_shape(sm.mesh, lm, t, g), Catch::Contains("coincide"));
  CHECK_THROWS_WITH(param::parameterise_shape(sm.mesh, {0, 5, 0}, std::nullopt, g), Catch::Contains("same vertex"));
}

// A copy of a mesh that differs only by a similarity (scale by a factor that is not a power of 2,
// a turn, a move), and a copy of the collection's first shape added after it, must get the same
// parameterisation: the elastic distance between copies of one shape is then 0 instead of the
// 0.06-0.14 measured on TOSCA cat0 when every copy rounded its own way into another embedding
// (docs/parameterisation.md, "Invariance"). The creature's icosphere mesh has many exactly tied
// collapse costs, which a similarity turns into near-ties that round either way: the case that
// went wrong. Equality is exact because, in the embedding's canonical pose, both meshes round to
// the same coordinates and the same arithmetic follows.
TEST_CASE("similar copies, and the first shape's later copy, get the same parameterisation", "[param][prepare][invariance]") {
  const sphere::Grid g(36, 72);
  synth::CreatureOptions co;
  co.leg_bend_deg = {30.0, 10.0, -20.0, -35.0};
  const auto sm = synth::sample_mesh(synth::creature(co), 4);  // 2.6k vertices
  const auto first = param::parameterise_shape(sm.mesh, sm.landmark_vertices, std::nullopt, g);
  REQUIRE(first.distortion.flipped == 0);
  // the first shape's own copy, parameterised onto the layout it defined
  const auto later = param::parameterise_shape(sm.mesh, sm.landmark_vertices, first.targets, g);
  CHECK((later.embedding - first.embedding).cwiseAbs().maxCoeff() == 0.0);
  CHECK((later.samples - first.samples).cwiseAbs().maxCoeff() == 0.0);
  // similar copies: x -> s R x + t
  const Rotation R = Eigen::AngleAxisd(0.9, Vec3(1, 2, -0.5).normalized()).toRotationMatrix();
  for (const double s : {7.3, 0.013}) {
    const Eigen::RowVector3d t(4.0, -1.5, 250.0);
    mesh::TriMesh copy = sm.mesh;
    copy.V = (s * (sm.mesh.V * R.transpose())).rowwise() + t;
    const auto r = param::parameterise_shape(copy, sm.landmark_vertices, first.targets, g);
    INFO("scale " << s);
    CHECK((r.embedding - first.embedding).cwiseAbs().maxCoeff() == 0.0);
    // the samples are the copy's points at the same parameters (in the copy's units): round-off
    // of the map (1e-12 of the copy's size)
    const Points expect = (s * (first.samples * R.transpose())).rowwise() + t;
    CHECK((r.samples - expect).cwiseAbs().maxCoeff() < 1e-12 * (s + t.norm()));
  }
}

// Several starts of the embedding (roundings of its canonical pose): the result is the start with the
// lowest final energy, bit for bit that start's own parameterisation, still the same for a
// similar copy; the figures say which start it was. Out-of-range counts are refused.
TEST_CASE("embedding starts: the lowest-energy start is kept, and copies still agree", "[param][prepare][invariance]") {
  const sphere::Grid g(36, 72);
  const auto sm = synth::sample_mesh(synth::creature(), 4);
  const auto first = param::parameterise_shape(sm.mesh, sm.landmark_vertices, std::nullopt, g);
  std::vector<param::ParamResult> single;
  for (int turn = 0; turn < 3; ++turn) {
    param::ParamOptions o;
    o.embedding_starts = 1;
    o.embed.start = turn;
    single.push_back(param::parameterise_shape(sm.mesh, sm.landmark_vertices, first.targets, g, o));
    CHECK(single.back().start == turn);
    CHECK(single.back().landmark_error < 1e-10);
  }
  int best = 0;
  for (int t = 1; t < 3; ++t)
    if (single[t].embed_stats.energy < single[best].embed_stats.energy) best = t;
  INFO("energies " << single[0].embed_stats.energy << ", " << single[1].embed_stats.energy << ", " << single[2].embed_stats.energy);
  // the starts are different embeddings (else the option would do nothing)
  CHECK((single[1].embedding - single[0].embedding).cwiseAbs().maxCoeff() > 1e-3);
  param::ParamOptions o3;
  o3.embedding_starts = 3;
  const auto r = param::parameterise_shape(sm.mesh, sm.landmark_vertices, first.targets, g, o3);
  CHECK(r.start == best);
  CHECK(r.embedding_starts == 3);
  CHECK(r.embed_stats.energy == single[best].embed_stats.energy);
  CHECK((r.embedding - single[best].embedding).cwiseAbs().maxCoeff() == 0.0);
  const auto q = param::quality_figures(r);
  CHECK(q.at("param_embedding_starts") == 3);
  CHECK(q.at("param_embedding_start") == best);
  CHECK(param::quality_figures(single[0]).count("param_embedding_starts") == 0);  // one start: as before
  // a similar copy with three starts: the same result
  mesh::TriMesh copy = sm.mesh;
  const Rotation R = Eigen::AngleAxisd(-1.3, Vec3(0.2, 1, 0.4).normalized()).toRotationMatrix();
  copy.V = (2.9 * (sm.mesh.V * R.transpose())).rowwise() + Eigen::RowVector3d(-3, 8, 1);
  const auto rc = param::parameterise_shape(copy, sm.landmark_vertices, first.targets, g, o3);
  CHECK(rc.start == r.start);
  CHECK((rc.embedding - r.embedding).cwiseAbs().maxCoeff() == 0.0);
  for (int bad : {0, 9}) {
    param::ParamOptions ob;
    ob.embedding_starts = bad;
    CHECK_THROWS_AS(param::parameterise_shape(sm.mesh, sm.landmark_vertices, first.targets, g, ob), InvalidArgument);
  }
  {  // a start asked for with several starts would be ignored: refused
    param::ParamOptions ob;
    ob.embed.start = 2;
    CHECK_THROWS_WITH(param::parameterise_shape(sm.mesh, sm.landmark_vertices, first.targets, g, ob),
                      Catch::Contains("only with embedding_starts = 1"));
  }
}

// The starts run side by side: the same result, bit for bit, on one thread and on two (fixed
// counts, not the load-adaptive budget), for a later shape and for the first shape's two rounds.
TEST_CASE("embedding starts run side by side: bitwise the same on 1 and 2 threads", "[param][prepare][invariance]") {
  const sphere::Grid g(36, 72);
  const auto sm = synth::sample_mesh(synth::creature(), 4);
  param::ParamOptions o1;
  o1.embedding_starts = 1;
  const auto first = param::parameterise_shape(sm.mesh, sm.landmark_vertices, std::nullopt, g, o1);
  param::ParamOptions o3;
  o3.embedding_starts = 3;
  for (const bool with_targets : {true, false}) {
    auto run = [&] {
      return param::parameterise_shape(sm.mesh, sm.landmark_vertices,
                                       with_targets ? std::optional<Points>(first.targets) : std::nullopt, g, o3);
    };
    const auto one = test::with_threads(1, run), two = test::with_threads(2, run);
    CHECK(one.start == two.start);
    CHECK((one.embedding - two.embedding).cwiseAbs().maxCoeff() == 0.0);
    CHECK((one.targets - two.targets).cwiseAbs().maxCoeff() == 0.0);
  }
}

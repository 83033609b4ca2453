// The library workflow: mesh inputs (check, repair, landmark remap), option structs to and from
// JSON, and the atlas workflow (add, resume, pairs, registrations and geodesics stored with
// options that read back).
#include <fstream>

#include <nlohmann/json.hpp>

#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/pipeline/retrieval_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/synth/shapes.h"
#include "creature_files.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("mesh inputs: a repairable mesh is repaired and its landmarks follow", "[pipeline]") {
  const std::string dir = test::output_dir("pipeline_mesh_input");
  mesh::TriMesh m = synth::icosphere(2);
  // an open face (a 3-edge hole) and an unreferenced vertex at the front: both safe repairs
  mesh::TriMesh open;
  open.V.resize(m.V.rows() + 1, 3);
  open.V << Vec3(5, 5, 5).transpose(), m.V;
  open.F = (m.F.bottomRows(m.F.rows() - 1).array() + 1).matrix();
  mesh::write_mesh(dir + "/open.off", open);
  std::ofstream(dir + "/lm.txt") << "1 # a\n11 # b\n21 # c\npair a b\n";
  const pipeline::MeshInput in = pipeline::read_mesh_input(dir + "/open.off", dir + "/lm.txt");
  CHECK(in.repaired());
  CHECK(in.repair.at("repair_holes_closed") == 1);
  CHECK(in.repair.at("repair_vertices_dropped") == 1);
  CHECK(in.vertex_map[0] == -1);
  REQUIRE(in.landmarks.size() == 3);
  for (int k = 0; k < 3; ++k) {
    const int input_vertex = std::vector<int>{1, 11, 21}[k];
    CHECK(in.landmarks.items[k].vertex == in.vertex_map[input_vertex]);
    CHECK((in.mesh.V.row(in.landmarks.items[k].vertex) - open.V.row(input_vertex)).norm() == 0.0);
  }
  CHECK(in.landmarks.mirror_pairs == std::vector<std::pair<int, int>>{{0, 1}});
  // a landmark on the vertex the repair drops, and a mesh that is not usable: one clear error each
  std::ofstream(dir + "/lm_bad.txt") << "0 # a\n11 # b\n21 # c\n";
  CHECK_THROWS_WITH(pipeline::read_mesh_input(dir + "/open.off", dir + "/lm_bad.txt"),
                    Catch::Contains("lm_bad.txt") && Catch::Contains("no face uses"));
  CHECK_THROWS_WITH(pipeline::read_mesh_input(test::source_dir() + "/data/malformed/torus.off", ""),
                    Catch::Contains("torus.off") && Catch::Contains("not usable") && Catch::Contains("genus"));
}

TEST_CASE("options to JSON and back, and clear errors for bad JSON", "[pipeline]") {
  registration::RegistrationOptions r;
  r.degrees = {2, 5};
  r.max_iterations = {7, 9};
  r.min_jacobian = 0.3;
  r.gradient = registration::GradientForm::Continuum;
  r.rotation_search = false;
  const auto r2 = pipeline::registration_options_from_json(pipeline::to_json(r));
  CHECK(r2.degrees == r.degrees);
  CHECK(r2.max_iterations == r.max_iterations);
  CHECK(r2.min_jacobian == r.min_jacobian);
  CHECK(r2.gradient == r.gradient);
  CHECK(r2.rotation_search == false);
  CHECK(pipeline::to_json(r2) == pipeline::to_json(r));
  // the feature weight is written only when set, so the options strings of plain registrations
  // (compared by the atlas to reuse stored matrices, means and queries) are what they were
  CHECK_THAT(pipeline::to_json(r), !Catch::Contains("feature_weight"));
  r.features.weight = 2.5;
  CHECK_THAT(pipeline::to_json(r), Catch::Contains("\"feature_weight\":2.5"));
  CHECK(pipeline::registration_options_from_json(pipeline::to_json(r)).features.weight == 2.5);
  r.features.weight = 0;
  shape_space::DistanceOptions d;
  d.path.levels = {{3, 2, 3, 11}, {6, 5, 1, 13}};
  d.path.rel_tol = 1e-7;
  d.symmetric = false;
  const auto d2 = pipeline::distance_options_from_json(pipeline::to_json(d));
  CHECK(pipeline::to_json(d2) == pipeline::to_json(d));
  CHECK(d2.path.levels.back().max_iterations == 13);
  shape_space::LogOptions lo;
  lo.register_shapes = false;
  CHECK(pipeline::to_json(pipeline::log_options_from_json(pipeline::to_json(lo))) == pipeline::to_json(lo));
  shape_space::ExpOptions eo;
  eo.steps = 16;
  CHECK(pipeline::exp_options_from_json(pipeline::to_json(eo)).steps == 16);
  param::ParamOptions po;
  po.embed.area_weight = 0.5;
  po.fidelity = false;
  const auto po2 = pipeline::param_options_from_json(pipeline::to_json(po));
  CHECK(po2.embed.area_weight == 0.5);
  CHECK(po2.fidelity == false);
  // the keys added later are written only when set (the default strings, which stored results are
  // compared by, do not change), and when set they reach the string and come back
  for (const char* key : {"pre_shape", "stop_on_failed_step", "landmark_flow", "flow_sweeps", "flow_level", "force_flow",
                          "force_untangle", "untangle_level", "untangle_relax_iterations"}) {
    INFO(key);
    CHECK_THAT(pipeline::to_json(shape_space::DistanceOptions{}) + pipeline::to_json(shape_space::ExpOptions{}) +
                   pipeline::to_json(param::ParamOptions{}) + pipeline::to_json(stats::KarcherOptions{}),
               !Catch::Contains(key));
  }
  // a key added later and written always (its default changed what is computed): present in
  // every new string, and a string without it (stored before) reads as what was computed then
  CHECK_THAT(pipeline::to_json(shape_space::DistanceOptions{}), Catch::Contains("choice_iterations"));
  {
    nlohmann::json old = nlohmann::json::parse(pipeline::to_json(shape_space::DistanceOptions{}));
    old.erase("choice_iterations");
    CHECK(pipeline::distance_options_from_json(old.dump()).choice_iterations == 0);
    shape_space::DistanceOptions zero;
    zero.choice_iterations = 0;
    CHECK(pipeline::to_json(zero) != pipeline::to_json(shape_space::DistanceOptions{}));
    CHECK(pipeline::distance_options_from_json(pipeline::to_json(zero)).choice_iterations == 0);
    CHECK(pipeline::distance_options_from_json(pipeline::to_json(shape_space::DistanceOptions{})).choice_iterations == 4);
  }
  shape_space::DistanceOptions dp;
  dp.path.pre_shape = false;
  CHECK(pipeline::to_json(dp) != pipeline::to_json(shape_space::DistanceOptions{}));
  CHECK_FALSE(pipeline::distance_options_from_json(pipeline::to_json(dp)).path.pre_shape);
  shape_space::ExpOptions ep;
  ep.pre_shape = false;
  ep.stop_on_failed_step = true;
  const auto ep2 = pipeline::exp_options_from_json(pipeline::to_json(ep));
  CHECK_FALSE(ep2.pre_shape);
  CHECK(ep2.stop_on_failed_step);
  param::ParamOptions pf;
  pf.landmark_flow = false;
  pf.embed.flow_sweeps = 7;
  pf.embed.flow_level = 300;
  pf.embed.force_flow = true;
  pf.embed.force_untangle = true;
  pf.embed.untangle_level = 500;
  pf.embed.untangle_relax_iterations = 99;
  pf.embed.start = 2;
  pf.embedding_starts = 3;
  CHECK_THAT(pipeline::to_json(param::ParamOptions{}), !Catch::Contains("embedding_starts") && !Catch::Contains("start"));
  const auto pf2 = pipeline::param_options_from_json(pipeline::to_json(pf));
  CHECK(pf2.embed.start == 2);
  CHECK(pf2.embedding_starts == 3);
  CHECK_FALSE(pf2.landmark_flow);
  CHECK(pf2.embed.flow_sweeps == 7);
  CHECK(pf2.embed.flow_level == 300);
  CHECK(pf2.embed.force_flow);
  CHECK(pf2.embed.force_untangle);
  CHECK(pf2.embed.untangle_level == 500);
  CHECK(pf2.embed.untangle_relax_iterations == 99);
  CHECK(pipeline::to_json(pf2) == pipeline::to_json(pf));
  // absent keys keep their defaults
  CHECK(pipeline::registration_options_from_json("{\"kappa\": 0.25}").kappa == 0.25);
  CHECK(pipeline::registration_options_from_json("{}").degrees == registration::RegistrationOptions().degrees);
  // errors name the key
  CHECK_THROWS_WITH(pipeline::registration_options_from_json("{\"kapa\": 1}"), Catch::Contains("unknown option 'kapa'"));
  CHECK_THROWS_WITH(pipeline::registration_options_from_json("{\"kappa\": \"x\"}"), Catch::Contains("'kappa': wrong type"));
  CHECK_THROWS_WITH(pipeline::registration_options_from_json("{\"gradient\": \"exact\"}"), Catch::Contains("'gradient'"));
  CHECK_THROWS_WITH(pipeline::registration_options_from_json("{\"degrees\": [3, 6]}"), Catch::Contains("same number of levels"));
  CHECK_THROWS_WITH(pipeline::distance_options_from_json("{\"path\": {\"levels\": [{\"steps\": 4, \"deg\": 2}]}}"),
                    Catch::Contains("unknown option 'path.levels[0].deg'"));
  CHECK_THROWS_WITH(pipeline::path_options_from_json("{\"levels\": ["), Catch::Contains("not valid JSON"));
}

TEST_CASE("the atlas workflow: add with pairs, resume, register and geodesic stored with their options", "[pipeline]") {
  const std::string dir = test::output_dir("pipeline_atlas");
  const std::string atlas = dir + "/a.h5";
  std::vector<pipeline::AddItem> items;
  for (int i = 0; i < 2; ++i) {
    synth::CreatureOptions o;
    o.leg_bend_deg = {10.0 + 30 * i, 10, -10, -10};
    items.push_back(test::write_creature_files(dir, "c" + std::to_string(i), o, 2, "creature"));
  }
  io::AtlasWriter::create(atlas, sphere::Grid(24, 48));
  std::vector<pipeline::AddEvent::Kind> kinds;
  const auto sum = pipeline::add_shapes(atlas, items, {}, [&](const pipeline::AddEvent& e) { kinds.push_back(e.kind); });
  CHECK(sum.added == 2);
  CHECK(sum.failed == 0);
  using K = pipeline::AddEvent::Kind;
  CHECK(kinds == std::vector<K>{K::Parameterised, K::Added, K::Parameterised, K::Added});
  {
    const io::AtlasReader r(atlas);
    const auto st = r.standard_landmarks();
    REQUIRE(st);
    CHECK(st->mirror_pairs == synth::creature().mirror_pairs);
    const auto pre = pipeline::load_pre_shape(r, pipeline::resolve_shape(r, "c1"));
    CHECK(pre.landmarks().rows() == 6);
    CHECK_THROWS_WITH(pipeline::resolve_shape(r, "nobody"), Catch::Contains("no shape with id or name 'nobody'"));
  }
  // running again skips both (same SHA-256)
  const auto again = pipeline::add_shapes(atlas, items);
  CHECK(again.added == 0);
  CHECK(again.skipped == 2);
  registration::RegistrationOptions ro;
  ro.degrees = {3, 5};
  ro.max_iterations = {20, 20};
  const auto reg = pipeline::register_in_atlas(atlas, "c0", "c1", ro);
  CHECK(reg.result.final_energy < reg.energy_before);
  shape_space::DistanceOptions dopt;
  dopt.symmetric = false;
  dopt.path.levels = {{4, 4, 3, 40}, {4, 4, 1, 20}};
  const auto geo = pipeline::geodesic_in_atlas(atlas, "s000001", "s000002", dopt, true);
  CHECK(geo.result.distance > 0);
  const io::AtlasReader r(atlas);
  const auto rec = r.registration("s000001", "s000002");
  CHECK_THAT(rec.options_json, Catch::Contains("\"landmarks\": 6"));
  const auto g = r.geodesic("s000001", "s000002");
  CHECK(g.path.size() == 5);
  CHECK(g.length == geo.result.distance);
}

TEST_CASE("the atlas workflow: the most typical shape sets the layout when asked", "[pipeline]") {
  // c0, listed first, has long legs and neck (its landmark distances differ most from the
  // others'); c1-c3 are one creature with a few knee bends. With typical_layout, one of c1-c3 is
  // added first (id s000001) and sets the layout, the others follow in their listed order; without
  // it c0 does.
  const std::string dir = test::output_dir("pipeline_typical_layout");
  std::vector<pipeline::AddItem> items;
  synth::CreatureOptions odd;
  odd.leg_length = 1.8;
  odd.neck_length = 0.9;
  items.push_back(test::write_creature_files(dir, "c0", odd, 2, "creature"));
  for (int i = 1; i <= 3; ++i) {
    synth::CreatureOptions o;
    o.leg_bend_deg = {10.0 + 8 * i, 10, -10, -10};
    items.push_back(test::write_creature_files(dir, "c" + std::to_string(i), o, 2, "creature"));
  }
  using K = pipeline::AddEvent::Kind;
  for (bool typical : {true, false}) {
    const std::string atlas = dir + (typical ? "/typical.h5" : "/first.h5");
    io::AtlasWriter::create(atlas, sphere::Grid(24, 48));
    pipeline::AddOptions o;
    o.typical_layout = typical;
    std::vector<std::string> added, chosen;
    std::vector<std::pair<int, int>> reading;  // the pre-pass's progress, before anything is added
    const auto sum = pipeline::add_shapes(atlas, items, o, [&](const pipeline::AddEvent& e) {
      if (e.kind == K::Added) added.push_back(e.item->mesh);
      if (e.kind == K::LayoutChosen) chosen.push_back(e.item->mesh);
      if (e.kind == K::ChoosingLayout) {
        CHECK(added.empty());
        CHECK(chosen.empty());
        reading.emplace_back(e.done, e.total);
      }
    });
    if (typical) {  // one report per mesh read after the first, the last one complete
      REQUIRE(reading.size() == 4);
      for (int k = 0; k < 4; ++k) CHECK(reading[static_cast<size_t>(k)] == std::pair<int, int>(k + 1, 4));
    } else {
      CHECK(reading.empty());
    }
    REQUIRE(sum.added == 4);
    REQUIRE(added.size() == 4);
    if (typical) {
      REQUIRE(chosen.size() == 1);
      CHECK(chosen[0] != items[0].mesh);
      CHECK(added[0] == chosen[0]);
      std::vector<std::string> rest;  // the others in their listed order
      for (const auto& it : items)
        if (it.mesh != chosen[0]) rest.push_back(it.mesh);
      CHECK(std::vector<std::string>(added.begin() + 1, added.end()) == rest);
    } else {
      CHECK(chosen.empty());
      CHECK(added[0] == items[0].mesh);
    }
    const io::AtlasReader r(atlas);
    CHECK(r.shape(r.shape_ids().front()).source_path == added[0]);
    // the layout is the first added shape's own: its landmarks sit on it without a warp
    const auto first = pipeline::load_pre_shape(r, r.shape_ids().front());
    REQUIRE(r.standard_landmarks());
    CHECK((first.landmarks() - r.standard_landmarks()->positions).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("add lists: a column too many is an error naming the line, comments and '-' are read", "[pipeline]") {
  const std::string dir = test::output_dir("add_list");
  std::ofstream(dir + "/ok.txt") << "# shapes\na.off a.txt cat cat_a  # the first\nb.off - dog\n\n";
  const auto items = pipeline::read_add_list(dir + "/ok.txt");
  REQUIRE(items.size() == 2);
  CHECK(items[0].name == "cat_a");
  CHECK(items[0].label == "cat");
  CHECK(items[1].landmarks.empty());  // '-': none
  CHECK(items[1].name.empty());
  std::ofstream(dir + "/bad.txt") << "a.off a.txt cat cat_a\nb.off b.txt cat name extra\n";
  CHECK_THROWS_WITH(pipeline::read_add_list(dir + "/bad.txt"), Catch::Contains("line 2: 'extra' after NAME"));
}

TEST_CASE("add: a name of the form of a shape id is refused before any work", "[pipeline]") {
  const std::string dir = test::output_dir("add_id_name");
  const std::string atlas = dir + "/a.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(8, 16), true);
  pipeline::AddItem it;
  it.mesh = dir + "/none.off";  // never read: the names are checked first
  it.name = "s000002";
  CHECK_THROWS_WITH(pipeline::add_shapes(atlas, {it}), Catch::Contains("has the form of a shape id"));
  CHECK(io::AtlasReader(atlas).shape_ids().empty());
  // the one wording (add, `atlas add --name`, the study config): only 's' and exactly 6 digits
  CHECK_THAT(pipeline::shape_name_problem("s000002"), Catch::StartsWith("has the form of a shape id") && Catch::EndsWith("choose another"));
  for (const char* fine : {"", "s00002", "s0000023", "S000002", "s00000x", "cat0"}) CHECK(pipeline::shape_name_problem(fine).empty());
}

// Through the atlas, as a user meets it: a mesh, a copy of it scaled by 3.7, turned and moved, and
// an identical copy under another name (different bytes: a comment line) are three shapes at
// distance 0 from each other, while a second creature is not. Before the embedding took a
// canonical pose and the first shape the same rotation path as the others, such copies were
// 0.06-0.14 apart on TOSCA cat0 (docs/parameterisation.md, "Invariance"). Tolerance 1e-9: the
// copies' q-maps agree to round-off (1e-15 measured on the default grid), and the registration and
// path-straightening of two equal shapes stop at once; a different creature is 0.01 or more away.
TEST_CASE("the atlas workflow: similar copies of a mesh are at distance 0", "[pipeline][invariance]") {
  const std::string dir = test::output_dir("pipeline_copies");
  const std::string atlas = dir + "/a.h5";
  synth::CreatureOptions o;
  o.leg_bend_deg = {25.0, 10, -15, -30};
  std::vector<pipeline::AddItem> items = {test::write_creature_files(dir, "c0", o, 3, "creature")};
  const mesh::TriMesh m = mesh::read_mesh(dir + "/c0.off");
  const Rotation R = Eigen::AngleAxisd(2.1, Vec3(0.3, -1, 0.6).normalized()).toRotationMatrix();
  mesh::TriMesh moved = m;
  moved.V = (3.7 * (m.V * R.transpose())).rowwise() + Eigen::RowVector3d(-12.0, 0.25, 7.5);
  mesh::write_mesh(dir + "/moved.off", moved);
  items.push_back({dir + "/moved.off", dir + "/c0.txt", "creature", "moved"});
  {
    std::ifstream in(dir + "/c0.off");
    std::ofstream out(dir + "/same.off");
    std::string line;
    std::getline(in, line);
    out << line << "\n# the same mesh\n" << in.rdbuf();
  }
  items.push_back({dir + "/same.off", dir + "/c0.txt", "creature", "same"});
  synth::CreatureOptions o2;
  o2.leg_bend_deg = {-20.0, 30, 10, -5};
  items.push_back(test::write_creature_files(dir, "c2", o2, 3, "creature"));
  io::AtlasWriter::create(atlas, sphere::Grid(24, 48));
  const auto sum = pipeline::add_shapes(atlas, items);
  REQUIRE(sum.added == 4);
  const auto d = pipeline::distances_in_atlas(atlas, {}).matrix.d;
  INFO("distances\n" << d);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) CHECK(d(a, b) < 1e-9);
  for (int a = 0; a < 3; ++a) CHECK(d(a, 3) > 0.01);
}

// A query mesh is parameterised as the atlas's shapes were (pipeline::atlas_param_options, from
// their quality figures): an atlas built with one embedding start and area weight 1 gives the same
// mesh, as a query, distance 0 to its stored copy (to round-off, 1e-9 as above); parameterised with
// the defaults instead (three starts, area weight 2) it is another embedding, measurably away.
TEST_CASE("a query mesh is parameterised with the atlas's own options", "[pipeline][query]") {
  const std::string dir = test::output_dir("pipeline_query_options");
  synth::CreatureOptions o;
  o.leg_bend_deg = {20.0, -10, 15, -25};
  const pipeline::AddItem item = test::write_creature_files(dir, "c0", o, 3, "creature");
  const std::string plain = dir + "/one.h5", usual = dir + "/usual.h5";
  io::AtlasWriter::create(plain, sphere::Grid(24, 48));
  io::AtlasWriter::create(usual, sphere::Grid(24, 48));
  pipeline::AddOptions one;
  one.param.embedding_starts = 1;
  one.param.embed.area_weight = 1.0;
  REQUIRE(pipeline::add_shapes(plain, {item}, one).added == 1);
  REQUIRE(pipeline::add_shapes(usual, {item}).added == 1);
  {
    const auto p = pipeline::atlas_param_options(io::AtlasReader(plain));
    CHECK(p.embedding_starts == 1);
    CHECK(p.embed.area_weight == 1.0);
    const auto u = pipeline::atlas_param_options(io::AtlasReader(usual));
    CHECK(u.embedding_starts == param::ParamOptions{}.embedding_starts);
    CHECK(u.embed.area_weight == param::ParamOptions{}.embed.area_weight);
  }
  stats::RetrievalOptions ro;
  ro.k = 1;
  for (const std::string& atlas : {plain, usual}) {
    const auto q = pipeline::query_mesh(atlas, item.mesh, item.landmarks, ro);
    REQUIRE(q.result.distances.size() == 1);
    INFO(atlas << ": distance to the stored copy " << q.result.distances[0]);
    CHECK(q.result.distances[0] < 1e-9);
  }
  // the same mesh with the default options against the one-start atlas's shape: not the same
  // parameterisation (what the query got before it read the atlas's options)
  const io::AtlasReader r(plain);
  const auto grid = std::make_shared<const sphere::Grid>(r.grid());
  const shape_space::PreShape dflt = pipeline::mesh_pre_shape(item.mesh, item.landmarks, grid, *r.standard_landmarks());
  const shape_space::PreShape own = pipeline::mesh_pre_shape(item.mesh, item.landmarks, grid, *r.standard_landmarks(),
                                                             pipeline::atlas_param_options(r));
  const shape_space::PreShape stored = pipeline::load_pre_shape(r, "s000001", grid);
  CHECK(test::max_abs_diff(own.surface(), stored.surface()) < 1e-12);
  CHECK(test::max_abs_diff(dflt.surface(), stored.surface()) > 1e-3);
}

// An atlas's later shapes follow its earlier ones: with AddOptions::*_from_atlas (what `atlas add`
// sets for a flag not given) the area weight and the number of embedding starts come from the
// first parameterised shape's quality figures; into an atlas without one, and for an option not
// asked to follow, `param` holds as given.
TEST_CASE("shapes added later are parameterised as the atlas's earlier ones unless told otherwise", "[pipeline]") {
  const std::string dir = test::output_dir("pipeline_add_options");
  synth::CreatureOptions o;
  std::vector<pipeline::AddItem> items;
  for (int k = 0; k < 6; ++k) {
    o.leg_bend_deg = {5.0 * k, -4.0 * k, 3.0 * k, -2.0 * k};
    items.push_back(test::write_creature_files(dir, "c" + std::to_string(k), o, 3, "creature"));
  }
  const std::string atlas = dir + "/a.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(16, 32));
  CHECK_FALSE(pipeline::recorded_param_options(io::AtlasReader(atlas)).has_value());
  pipeline::AddOptions one;  // nothing to follow yet: the options as given
  one.param.embedding_starts = 1;
  one.param.embed.area_weight = 1.0;
  one.area_weight_from_atlas = one.embedding_starts_from_atlas = true;
  REQUIRE(pipeline::add_shapes(atlas, {items[0]}, one).added == 1);
  pipeline::AddOptions follow;  // the defaults (3 starts, area weight 2), both to follow the atlas
  follow.area_weight_from_atlas = follow.embedding_starts_from_atlas = true;
  REQUIRE(pipeline::add_shapes(atlas, {items[1]}, follow).added == 1);
  pipeline::AddOptions own;  // neither follows
  own.param.embedding_starts = 2;
  REQUIRE(pipeline::add_shapes(atlas, {items[2]}, own).added == 1);
  // the command: a flag not given follows the atlas, a flag given wins
  const auto plain = test::run_atlas_cli({"add", atlas, items[3].mesh, "--landmarks", items[3].landmarks});
  REQUIRE(plain.status == 0);
  const auto starts = test::run_atlas_cli({"add", atlas, items[4].mesh, "--landmarks", items[4].landmarks, "--embedding-starts", "3"});
  REQUIRE(starts.status == 0);
  const auto weight = test::run_atlas_cli({"add", atlas, items[5].mesh, "--landmarks", items[5].landmarks, "--area-weight", "2"});
  REQUIRE(weight.status == 0);
  const io::AtlasReader r(atlas);
  auto figure = [&](const std::string& id, const std::string& key) {
    const auto q = r.shape(id).quality;
    const auto it = q.find(key);
    return it == q.end() ? -1.0 : it->second;  // absent: one start
  };
  const std::vector<std::pair<double, double>> want = {{1.0, -1}, {1.0, -1}, {2.0, 2}, {1.0, -1}, {1.0, 3}, {2.0, -1}};
  for (size_t k = 0; k < want.size(); ++k) {
    const std::string id = "s00000" + std::to_string(k + 1);
    INFO(id);
    CHECK(figure(id, "param_area_weight") == want[k].first);
    CHECK(figure(id, "param_embedding_starts") == want[k].second);
  }
  const auto rec = pipeline::recorded_param_options(r);
  REQUIRE(rec.has_value());
  CHECK(rec->embedding_starts == 1);
  CHECK(rec->embed.area_weight == 1.0);
}

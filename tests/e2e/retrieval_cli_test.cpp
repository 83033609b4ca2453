// atlas query on a small synthetic atlas: the pruned neighbours equal --brute-force and the stored
// distance matrix bit for bit, far shapes skip their geodesics, a new mesh can be the query, and
// bad command lines exit 2, bad inputs 1. query_in_atlas (the study's query stage) on the same
// atlas: query_mesh's ranking, the vote, class-mean distances, and what makes it recompute.
#include <fstream>
#include <nlohmann/json.hpp>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/pipeline/retrieval_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/synth/shapes.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
using test::run_atlas_cli;

namespace {

// Six star shapes (162 vertices, six landmarks) on a 16 x 32 grid: the first three one star at
// amplitudes 0.25, 0.27, 0.23 (near each other), the last three other stars at 0.45 (far).
std::string planted_star_atlas(const std::string& dir) {
  std::ofstream list(dir + "/list.txt");
  const std::vector<std::pair<double, std::uint64_t>> stars = {{0.25, 40}, {0.27, 40}, {0.23, 40},
                                                               {0.45, 41}, {0.45, 42}, {0.45, 43}};
  for (size_t i = 0; i < stars.size(); ++i) {
    const auto shape = synth::star_shape({4, stars[i].first, stars[i].second});
    const auto sm = synth::sample_mesh(shape, 2);
    const std::string name = dir + "/star" + std::to_string(i);
    mesh::write_mesh(name + ".off", sm.mesh);
    std::ofstream lm(name + ".txt");
    for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) lm << sm.landmark_vertices[k] << " # " << shape.landmark_names[k] << "\n";
    list << name << ".off " << name << ".txt " << (i < 3 ? "near" : "far") << "\n";
  }
  list.close();
  const std::string atlas = dir + "/a.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(16, 32), true);
  REQUIRE(run_atlas_cli({"add", atlas, "--list", dir + "/list.txt"}, {300}).status == 0);
  return atlas;
}

nlohmann::json json_of(const test::ProcessResult& r) { return nlohmann::json::parse(r.output.substr(r.output.find('{'))); }

}  // namespace

TEST_CASE("atlas query: pruned = brute force = the stored matrix, far shapes skipped, mesh queries, exit codes",
          "[e2e][stats][retrieval]") {
  const std::string dir = test::output_dir("retrieval_cli");
  const std::string atlas = planted_star_atlas(dir);
  const auto p = run_atlas_cli({"query", atlas, "--shape", "s000001", "--k", "2", "--json"}, {300});
  INFO(p.output);
  REQUIRE(p.status == 0);
  const auto b = run_atlas_cli({"query", atlas, "--shape", "s000001", "--k", "2", "--json", "--brute-force"}, {300});
  INFO(b.output);
  REQUIRE(b.status == 0);
  const auto pj = json_of(p), bj = json_of(b);
  CHECK(pj["query"] == "s000001");
  CHECK(pj["candidates"].size() == 5);
  CHECK(pj["nearest"] == bj["nearest"]);  // ids, distances (17 digits: bit for bit) and bounds
  CHECK(pj["nearest"][0]["label"] == "near");
  CHECK(pj["nearest"][1]["label"] == "near");
  CHECK(bj["geodesics_skipped"] == 0);
  CHECK(pj["geodesics_skipped"].get<int>() + pj["geodesics_computed"].get<int>() == 5);
  CHECK(pj["geodesics_skipped"].get<int>() >= 1);
  WARN("skipped " << pj["geodesics_skipped"] << " of 5 geodesics");
  for (const auto& c : bj["candidates"]) CHECK(c["lower_bound"].get<double>() <= c["distance"].get<double>());
  // the stored matrix (atlas distances, the same distance function and options) holds the same numbers
  // (15 pairs: a few seconds, but minutes under the sanitizers, hence the long limit)
  const auto m = run_atlas_cli({"distances", atlas, "--json"}, {600});
  REQUIRE(m.status == 0);
  const auto mj = json_of(m);
  const std::vector<std::string> ids = mj["ids"];
  for (const auto& c : bj["candidates"]) {
    const size_t at = static_cast<size_t>(std::find(ids.begin(), ids.end(), c["id"].get<std::string>()) - ids.begin());
    CHECK(c["distance"].get<double>() == mj["matrix"][0][at].get<double>());
  }
  // a new mesh: a copy of star0 is nearest to s000001 (its own shape) at distance ~0
  const auto q = run_atlas_cli({"query", atlas, dir + "/star0.off", "--landmarks", dir + "/star0.txt", "--k", "1", "--json"}, {300});
  INFO(q.output);
  REQUIRE(q.status == 0);
  const auto qj = json_of(q);
  CHECK(qj["nearest"].size() == 1);
  CHECK(qj["nearest"][0]["id"] == "s000001");
  CHECK(qj["candidates"].size() == 6);
  const auto t = run_atlas_cli({"query", atlas, "--shape", "s000004", "--k", "2"}, {300});
  CHECK(t.status == 0);
  CHECK(t.output.find("skipped by the lower bound") != std::string::npos);
  // usage errors: 2; bad inputs: 1
  CHECK(run_atlas_cli({"query", atlas}).status == 2);                                                  // neither
  CHECK(run_atlas_cli({"query", atlas, dir + "/star0.off"}).status == 2);                              // no --landmarks
  CHECK(run_atlas_cli({"query", atlas, dir + "/star0.off", "--shape", "s000001"}).status == 2);        // both
  CHECK(run_atlas_cli({"query", atlas, "--shape", "s000001", "--k", "0"}).status == 2);                // K < 1
  CHECK(run_atlas_cli({"query", atlas, "--shape", "s999999"}).status == 1);                            // no such shape
  CHECK(run_atlas_cli({"query", atlas, dir + "/nothing.off", "--landmarks", dir + "/star0.txt"}).status == 1);
  // the query's landmarks must be the atlas's: same names in the same order (a swap would hold
  // each landmark onto another's position), and no pairs the atlas does not have
  const std::string lm = read_file(dir + "/star0.txt");
  std::string swapped = lm;
  swapped.replace(swapped.find("# px"), 4, "# qq");
  std::ofstream(dir + "/renamed.txt") << swapped;
  std::ofstream(dir + "/paired.txt") << lm << "pair px nx\n";
  for (const char* cmd : {"query", "classify"})
    for (const auto& [file, says] : {std::pair{"renamed.txt", "landmarks named differently from the atlas's (px, nx"},
                                     std::pair{"paired.txt", "its left/right pairs differ from the atlas's"}}) {
      INFO(cmd << " " << file);
      const auto bad = run_atlas_cli({cmd, atlas, dir + "/star0.off", "--landmarks", dir + "/" + file}, {300});
      CHECK(bad.status == 1);
      CHECK(bad.output.find(says) != std::string::npos);
    }
}

TEST_CASE("query_in_atlas: query_mesh ranking, the vote, class means, resumed", "[pipeline][retrieval]") {
  const std::string dir = test::output_dir("query_in_atlas");
  const std::string atlas = planted_star_atlas(dir);
  const pipeline::QueryItem item{"q", dir + "/star1.off", dir + "/star1.txt", "near"};
  pipeline::QueryOptions o;
  o.k = 3;
  // no class mean yet: the nearest shapes are query_mesh's, bit for bit, and the 3-NN vote
  const pipeline::StoredQuery a = pipeline::query_in_atlas(atlas, item, o);
  CHECK(a.computed);
  stats::RetrievalOptions ro;
  ro.k = 3;
  const pipeline::AtlasQuery ref = pipeline::query_mesh(atlas, item.mesh, item.landmarks, ro);
  REQUIRE(a.record.nearest.size() == 3);
  for (size_t i = 0; i < 3; ++i) {
    CHECK(a.record.nearest[i] == ref.ids[static_cast<size_t>(ref.result.nearest[i])]);
    CHECK(a.record.distances[static_cast<Eigen::Index>(i)] == ref.result.distances[i]);
  }
  CHECK(a.record.nearest[0] == "s000002");  // its own mesh
  CHECK(a.record.predicted == "near");
  CHECK(a.record.mean_classes.empty());
  CHECK(a.record.nearest_mean.empty());
  {
    const io::AtlasReader r(atlas);
    REQUIRE(r.query_names() == std::vector<std::string>{"q"});
    CHECK(r.query("q").options_json == a.record.options_json);
    CHECK(r.query("q").predicted == "near");
  }
  // unchanged: reused; a changed label is rewritten, nothing computed
  CHECK_FALSE(pipeline::query_in_atlas(atlas, item, o).computed);
  pipeline::QueryItem relabelled = item;
  relabelled.label = "far";
  CHECK_FALSE(pipeline::query_in_atlas(atlas, relabelled, o).computed);
  CHECK(io::AtlasReader(atlas).query("q").label == "far");
  // class means change the inputs: recomputed, with d(mean, query) by shape_distance, bit for bit
  stats::KarcherOptions ko;
  ko.max_iterations = 0;
  pipeline::mean_in_atlas(atlas, {"s000001", "s000002", "s000003"}, "near", ko);
  pipeline::mean_in_atlas(atlas, {"s000004", "s000005", "s000006"}, "far", ko);
  const pipeline::StoredQuery b = pipeline::query_in_atlas(atlas, item, o);
  CHECK(b.computed);
  REQUIRE(b.record.mean_classes == std::vector<std::string>{"far", "near"});
  CHECK(b.record.nearest_mean == "near");
  {
    const io::AtlasReader r(atlas);
    const auto grid = std::make_shared<const sphere::Grid>(r.grid());
    const shape_space::PreShape q = pipeline::mesh_pre_shape(item.mesh, item.landmarks, grid, *r.standard_landmarks());
    for (size_t c = 0; c < 2; ++c) {
      const shape_space::PreShape mu = pipeline::load_mean(r, b.record.mean_classes[c]);
      shape_space::DistanceOptions d;
      d.landmarks = mu.landmarks();
      CHECK(b.record.mean_distances[static_cast<Eigen::Index>(c)] == shape_space::shape_distance(*grid, mu.surface(), q.surface(), d).distance);
    }
  }
  // another k: recomputed
  o.k = 2;
  const pipeline::StoredQuery k2 = pipeline::query_in_atlas(atlas, item, o);
  CHECK(k2.computed);
  CHECK(k2.record.nearest.size() == 2);
  CHECK(io::check_atlas(atlas).ok());
}

// atlas mean | pca | sample | export mean:NAME on a small synthetic atlas: what is stored, the
// JSON summaries, and a mean killed mid-run that leaves the atlas as it was.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/synth/shapes.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;
using test::run_atlas_cli;

namespace {

// n star shapes (162 vertices, six landmarks) in an atlas on a 16 x 32 grid: a mean step takes
// tenths of a second there
std::string small_atlas(const std::string& dir, int n) {
  std::ofstream list(dir + "/list.txt");
  for (int i = 0; i < n; ++i) {
    const auto shape = synth::star_shape({4, 0.25, static_cast<std::uint64_t>(40 + i)});
    const auto sm = synth::sample_mesh(shape, 2);
    const std::string name = dir + "/star" + std::to_string(i);
    mesh::write_mesh(name + ".off", sm.mesh);
    std::ofstream lm(name + ".txt");
    for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) lm << sm.landmark_vertices[k] << " # " << shape.landmark_names[k] << "\n";
    list << name << ".off " << name << ".txt " << (i < n - 1 ? "star" : "other") << "\n";
  }
  list.close();
  const std::string atlas = dir + "/a.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(16, 32), true);
  REQUIRE(run_atlas_cli({"add", atlas, "--list", dir + "/list.txt"}).status == 0);
  return atlas;
}

}  // namespace

TEST_CASE("atlas mean, pca, sample and export mean:NAME store and report what they computed", "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_cli");
  const std::string atlas = small_atlas(dir, 4);
  auto r = run_atlas_cli({"mean", atlas, "--class", "star", "--name", "stars", "--json"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  CHECK(j["ids"].size() == 3);
  CHECK(j["distances"].size() == 3);
  const auto& trace = j["trace"];
  for (size_t i = 1; i < trace.size(); ++i) CHECK(trace[i]["sum_squares"] <= trace[i - 1]["sum_squares"]);
  CHECK(trace.back()["sum_squares"] < trace.front()["sum_squares"]);  // the descent moved
  {
    const io::AtlasReader a(atlas);
    REQUIRE(a.mean_names() == std::vector<std::string>{"stars"});
    const io::MeanRecord m = a.mean("stars");
    CHECK(m.shape_ids.size() == 3);
    CHECK(m.shooting.size() == 3);
    CHECK(m.sum_squares.size() == static_cast<Eigen::Index>(trace.size()));
    // the stored distances are the lengths of the stored shooting vectors' geodesics: sum of
    // squares at the last iterate
    CHECK(m.distances.squaredNorm() == Approx(m.sum_squares[m.sum_squares.size() - 1]).epsilon(1e-12));
    for (const auto& id : m.shape_ids) CHECK(a.registration(io::mean_key("stars"), id).gamma.rows() == 16 * 32);
  }
  CHECK(io::check_atlas(atlas).ok());
  // PCA at the mean: sorted non-negative eigenvalues, explained variance summing to 1, scores per shape
  r = run_atlas_cli({"pca", atlas, "--mean", "stars", "--json", "--export-modes", dir + "/modes", "--export-count", "1"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto p = nlohmann::json::parse(r.output.substr(r.output.find('{'), r.output.rfind('}') - r.output.find('{') + 1));
  const std::vector<double> ev = p["eigenvalues"], ex = p["explained"];
  REQUIRE(!ev.empty());
  for (size_t k = 0; k + 1 < ev.size(); ++k) CHECK(ev[k] >= ev[k + 1]);
  CHECK(ev.back() >= 0);
  double sum = 0;
  for (double x : ex) sum += x;
  CHECK(sum == Approx(1.0).epsilon(1e-9));
  CHECK(p["scores"].size() == 3);
  for (const char* f : {"mode1_m2.ply", "mode1_m1.ply", "mode1_p0.ply", "mode1_p1.ply", "mode1_p2.ply"})
    CHECK(fs::exists(dir + "/modes/" + f));
  CHECK(io::AtlasReader(atlas).pca_model()->mean_name == "stars");
  // samples and the mean as a mesh
  CHECK(run_atlas_cli({"sample", atlas, "-n", "2", "--seed", "3", "-o", dir + "/samples"}).status == 0);
  CHECK(fs::exists(dir + "/samples/sample001.ply"));
  CHECK(run_atlas_cli({"export", atlas, "mean:stars", "-o", dir + "/mean.off"}).status == 0);
  CHECK(mesh::read_mesh(dir + "/mean.off").V.rows() == 16 * 32 + 2);
  CHECK(run_atlas_cli({"export", atlas, "mean:nothing", "-o", dir + "/none.off"}).status == 1);
  CHECK(run_atlas_cli({"mean", atlas, "--class", "star", "--shapes", "s000001"}).status == 2);
  // the mean of one shape has no variation: its PCA is one clear error, and the model stays
  REQUIRE(run_atlas_cli({"mean", atlas, "--class", "other", "--name", "lone"}).status == 0);
  r = run_atlas_cli({"pca", atlas, "--mean", "lone"});
  CHECK(r.status == 1);
  CHECK_THAT(r.output, Catch::Contains("mean 'lone' is of 1 shape: a PCA needs the mean of at least 2 shapes"));
  CHECK(io::AtlasReader(atlas).pca_model()->mean_name == "stars");
  CHECK(io::check_atlas(atlas).ok());
}

TEST_CASE("atlas mean killed mid-run leaves the atlas as it was, and the rerun finishes", "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_kill");
  const std::string atlas = small_atlas(dir, 3);
  const auto before = fs::file_size(atlas);
  // killed after 0.3 s: the mean takes longer (its log maps, then one commit at the end)
  const auto killed = run_atlas_cli({"mean", atlas, "--name", "m"}, {0.3, 0, {}});
  REQUIRE(killed.timed_out);
  CHECK(fs::file_size(atlas) == before);
  CHECK(io::AtlasReader(atlas).mean_names().empty());
  CHECK(io::check_atlas(atlas).ok());
  const auto rerun = run_atlas_cli({"mean", atlas, "--name", "m"});
  INFO(rerun.output);
  CHECK(rerun.status == 0);
  CHECK(io::AtlasReader(atlas).mean_names() == std::vector<std::string>{"m"});
}

TEST_CASE("atlas distances: symmetric, zero diagonal, triangle inequality, the same on 1 and 2 threads, resumable",
          "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_distances");
  const std::string atlas = small_atlas(dir, 4);
  auto matrix = [](const std::string& out) {
    const auto j = nlohmann::json::parse(out.substr(out.find('{')));
    return j;
  };
  const auto r2 = run_atlas_cli({"distances", atlas, "--json", "--batch", "1"}, {test::kDefaultLimitSeconds, 0, {"OMP_NUM_THREADS=2", "ATLAS_FIXED_THREADS=1"}});
  INFO(r2.output);
  REQUIRE(r2.status == 0);
  const auto j2 = matrix(r2.output);
  CHECK(j2["computed"] == 6);
  const std::vector<std::vector<double>> D = j2["matrix"];
  REQUIRE(D.size() == 4);
  for (size_t i = 0; i < 4; ++i) {
    CHECK(D[i][i] == 0);
    for (size_t k = 0; k < 4; ++k) {
      CHECK(D[i][k] == D[k][i]);  // the symmetric distance is one value per pair
      if (i != k) CHECK(D[i][k] > 0);
    }
  }
  // triangle inequality; 2% slack: each distance is an upper bound from a local registration
  // (measured violations on the real pairs of docs/geodesics.md: none; 2% leaves room)
  for (size_t i = 0; i < 4; ++i)
    for (size_t k = 0; k < 4; ++k)
      for (size_t l = 0; l < 4; ++l)
        if (i != k && k != l && i != l) CHECK(D[i][l] <= 1.02 * (D[i][k] + D[k][l]));
  // a rerun computes nothing; on one thread from scratch, the same values bitwise
  const auto again = matrix(run_atlas_cli({"distances", atlas, "--json"}).output);
  CHECK(again["computed"] == 0);
  CHECK(again["reused"] == 6);
  const std::string copy = dir + "/one.h5";
  fs::copy_file(atlas, copy);
  {
    io::AtlasWriter w(copy);  // drop the stored matrix: put an empty one
    io::DistanceMatrix empty;
    w.put_distances(empty);
    w.commit();
  }
  const auto r1 = run_atlas_cli({"distances", copy, "--json"}, {test::kDefaultLimitSeconds, 0, {"OMP_NUM_THREADS=1", "ATLAS_FIXED_THREADS=1"}});
  REQUIRE(r1.status == 0);
  CHECK(matrix(r1.output)["matrix"] == j2["matrix"]);
  // a subset reuses the stored pairs
  const auto sub = matrix(run_atlas_cli({"distances", atlas, "--shapes", "s000001,s000003", "--json"}).output);
  CHECK(sub["computed"] == 0);
  CHECK(sub["matrix"][0][1] == D[0][2]);
  // killed after its first committed pairs: the rerun computes only the rest
  const std::string k = dir + "/kill.h5";
  fs::copy_file(copy, k);
  {
    io::AtlasWriter w(k);
    io::DistanceMatrix empty;
    w.put_distances(empty);
    w.commit();
  }
  const auto killed = run_atlas_cli({"distances", k, "--batch", "1"}, {1.2, 0, {"OMP_NUM_THREADS=1", "ATLAS_FIXED_THREADS=1"}});
  const auto stored = io::AtlasReader(k).distances();
  const long long done = stored ? (stored->computed.cast<long long>().sum() - static_cast<long long>(stored->ids.size())) / 2 : 0;
  const auto rest = matrix(run_atlas_cli({"distances", k, "--json"}).output);
  CHECK(rest["computed"] == 6 - done);
  CHECK(rest["matrix"] == j2["matrix"]);
  WARN("killed after " << done << " of 6 pairs (" << (killed.timed_out ? "killed" : "finished") << "); the rerun computed "
                       << rest["computed"]);
}

TEST_CASE("atlas classify --loo: confusion matrices for the elastic distance and the q-map baseline, and MDS", "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_classify");
  const std::string atlas = small_atlas(dir, 4);  // three of class "star", one "other"
  const auto r = run_atlas_cli({"classify", atlas, "--loo", "--k", "1,3", "--baseline", "--json"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  for (const char* kind : {"elastic", "q_map_baseline"})
    for (const char* k : {"1", "3"}) {
      const auto& c = j[kind][k];
      const std::vector<std::vector<int>> conf = c["confusion"];
      int total = 0, right = 0;
      for (size_t i = 0; i < conf.size(); ++i)
        for (size_t p = 0; p < conf.size(); ++p) {
          total += conf[i][p];
          if (i == p) right += conf[i][p];
        }
      CHECK(total == 4);
      CHECK(c["accuracy"].get<double>() == Approx(right / 4.0));
      CHECK(c["classes"] == std::vector<std::string>{"other", "star"});
    }
  // the single "other" shape has no neighbour of its class: leave-one-out must miss it
  CHECK(j["elastic"]["1"]["confusion"][0][0] == 0);
  CHECK(!j.contains("nearest_mean"));  // no class means stored yet
  // with a mean per class: nearest class mean. The "other" class's mean is its one shape, at
  // distance 0 from it, so that shape is classified right whatever the rest
  REQUIRE(run_atlas_cli({"mean", atlas, "--class", "star", "--name", "stars", "--max-iterations", "2"}).status == 0);
  REQUIRE(run_atlas_cli({"mean", atlas, "--class", "other", "--name", "others"}).status == 0);
  const auto rm = run_atlas_cli({"classify", atlas, "--loo", "--k", "1", "--json"});
  INFO(rm.output);
  REQUIRE(rm.status == 0);
  const auto jm = nlohmann::json::parse(rm.output.substr(rm.output.find('{')));
  REQUIRE(jm.contains("nearest_mean"));
  const auto& nm = jm["nearest_mean"];
  CHECK(nm["means"] == std::vector<std::string>{"others", "stars"});
  CHECK(nm["mean_classes"] == std::vector<std::string>{"other", "star"});
  CHECK(nm["confusion"][0][0] == 1);
  int shapes = 0;
  for (const auto& row : nm["confusion"])
    for (int v : row) shapes += v;
  CHECK(shapes == 4);
  const std::vector<std::string> ids = jm["ids"], labels = jm["labels"];
  for (size_t i = 0; i < ids.size(); ++i)
    if (labels[i] == "other") CHECK(nm["distances"][i][0].get<double>() < 1e-9);
  CHECK(run_atlas_cli({"classify", atlas}).status == 2);  // --loo or a mesh
  // a new mesh: a copy of star1 (its own shape is in the atlas) is a star, its nearest neighbour
  // star1 at a distance below the others
  const auto c = run_atlas_cli({"classify", atlas, dir + "/star1.off", "--landmarks", dir + "/star1.txt", "--k", "1", "--json"});
  INFO(c.output);
  REQUIRE(c.status == 0);
  const auto cj = nlohmann::json::parse(c.output.substr(c.output.find('{')));
  CHECK(cj["predicted"] == "star");
  CHECK(cj["neighbours"][0]["id"] == "s000002");
  CHECK(cj["neighbours"].size() == 4);
  CHECK(run_atlas_cli({"classify", atlas, dir + "/star1.off"}).status == 2);  // needs --landmarks
  // options the mode does not use are refused, not ignored
  CHECK(run_atlas_cli({"classify", atlas, dir + "/star1.off", "--landmarks", dir + "/star1.txt", "--baseline"}).status == 2);
  CHECK(run_atlas_cli({"classify", atlas, dir + "/star1.off", "--landmarks", dir + "/star1.txt", "--k", "1,3"}).status == 2);
  CHECK(run_atlas_cli({"classify", atlas, "--loo", "--landmarks", dir + "/star1.txt"}).status == 2);
  CHECK(run_atlas_cli({"classify", atlas, "--loo", "--k", "1,1"}).status == 2);
  {  // k not below the shapes: said
    const auto big = run_atlas_cli({"classify", atlas, "--loo", "--k", "4"});
    CHECK(big.status == 0);
    CHECK_THAT(big.output, Catch::Contains("note: --k 4 is not below the 4 labelled shapes"));
  }
  // MDS of the stored matrix: 4 points in 2-D
  const auto m = run_atlas_cli({"distances", atlas, "--mds", "2", "--json"});
  const auto mj = nlohmann::json::parse(m.output.substr(m.output.find('{')));
  CHECK(mj["mds"].size() == 4);
  CHECK(mj["mds"][0].size() == 2);
  CHECK(mj["computed"] == 0);  // classify computed them all
  {  // more dimensions than 4 points span: the zero columns are said
    const auto m5 = run_atlas_cli({"distances", atlas, "--mds", "5", "--json"});
    CHECK(m5.status == 0);
    CHECK_THAT(m5.output, Catch::Contains("note: 4 shapes span at most 3 dimensions: MDS coordinates 4 to 5 are 0"));
    const auto j5 = nlohmann::json::parse(m5.output.substr(m5.output.find('{')));
    REQUIRE(j5["mds"].size() == 4);
    for (const auto& row : j5["mds"]) {
      REQUIRE(row.size() == 5);
      CHECK(row[3] == 0.0);
      CHECK(row[4] == 0.0);
    }
  }
}

TEST_CASE("atlas distances --plan, --task and --merge give the matrix of one run", "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_plan");
  const std::string atlas = small_atlas(dir, 4);
  const std::string whole = dir + "/whole.h5";
  fs::copy_file(atlas, whole);
  const auto one = run_atlas_cli({"distances", whole, "--json"});
  REQUIRE(one.status == 0);
  const auto ref = nlohmann::json::parse(one.output.substr(one.output.find('{')));
  // three tasks, run separately (any order, anywhere that can read the atlas), merged
  REQUIRE(run_atlas_cli({"distances", atlas, "--plan", "3", "-o", dir + "/plan"}).status == 0);
  std::vector<std::string> merge = {"distances", atlas, "--merge"};
  for (int k = 2; k >= 0; --k) {
    const std::string task = dir + "/plan/task_00" + std::to_string(k) + ".json", res = dir + "/res" + std::to_string(k) + ".json";
    const auto r = run_atlas_cli({"distances", "--task", task, "-o", res});
    INFO(r.output);
    REQUIRE(r.status == 0);
    merge.push_back(res);
  }
  CHECK(io::AtlasReader(atlas).distances() == std::nullopt);  // the tasks never write the atlas
  REQUIRE(run_atlas_cli(merge).status == 0);
  const auto after = run_atlas_cli({"distances", atlas, "--json"});
  const auto got = nlohmann::json::parse(after.output.substr(after.output.find('{')));
  CHECK(got["computed"] == 0);  // everything came from the merge
  CHECK(got["matrix"] == ref["matrix"]);
  // a plan of a complete matrix has nothing to do; a bad result file is one clear error
  REQUIRE(run_atlas_cli({"distances", atlas, "--plan", "2", "-o", dir + "/plan2"}).status == 0);
  CHECK(read_file(dir + "/plan2/task_000.json").find("\"pairs\": []") != std::string::npos);
  std::ofstream(dir + "/bad.json") << "{\"kind\": \"distance result\", \"pairs\": [[\"s000001\", \"s000009\"]], \"distances\": [0.1], \"options\": {}}";
  const auto bad = run_atlas_cli({"distances", atlas, "--merge", dir + "/bad.json"});
  CHECK(bad.status == 1);
  CHECK_THAT(bad.output, Catch::Contains("atlas: error: " + dir + "/bad.json: "));  // the result named, not the atlas
}

TEST_CASE("distance tasks run from any folder, a result of another atlas is refused, and options a mode does not use are refused",
          "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_plan_identity");
  const std::string atlas = small_atlas(dir, 3);
  // the same meshes added in the other order: an atlas with the same ids for other shapes
  {
    std::ifstream in(dir + "/list.txt");
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    std::ofstream out(dir + "/reversed.txt");
    for (auto it = lines.rbegin(); it != lines.rend(); ++it) out << *it << "\n";
  }
  const std::string other = dir + "/other.h5";
  io::AtlasWriter::create(other, sphere::Grid(16, 32), true);
  REQUIRE(run_atlas_cli({"add", other, "--list", dir + "/reversed.txt"}).status == 0);
  // a plan made with a relative path, its task run from the plan's own folder: the plan records
  // the atlas's absolute path
  const std::string sh = "/bin/sh";
  auto in_dir = [&](const std::string& where, const std::string& cmd) {
    std::vector<std::string> args;  // built one by one (an initializer list of temporaries trips -Warray-bounds)
    args.push_back("-c");
    args.push_back("cd \"$0\" && exec \"$1\" " + cmd);
    args.push_back(where);
    args.push_back(test::atlas_program());
    return test::run_process(sh, args);
  };
  REQUIRE(in_dir(dir, "distances other.h5 --plan 1 -o plan_other").status == 0);
  CHECK_THAT(read_file(dir + "/plan_other/task_000.json"), Catch::Contains("\"atlas\": \"" + other + "\""));
  CHECK_THAT(read_file(dir + "/plan_other/task_000.json"), Catch::Contains("\"shapes\""));
  const auto ran = in_dir(dir + "/plan_other", "distances --task task_000.json -o r.json");
  INFO(ran.output);
  REQUIRE(ran.status == 0);
  // its result merged into the first atlas: the ids exist there but are other shapes
  const auto foreign = run_atlas_cli({"distances", atlas, "--merge", dir + "/plan_other/r.json"});
  INFO(foreign.output);
  CHECK(foreign.status == 1);
  CHECK_THAT(foreign.output, Catch::Contains(dir + "/plan_other/r.json: its shape s000001 is not " + atlas + "'s s000001"));
  CHECK(io::AtlasReader(atlas).distances() == std::nullopt);  // nothing merged
  // and the task itself run against the first atlas (its atlas path edited): refused
  {
    std::string t = read_file(dir + "/plan_other/task_000.json");
    t.replace(t.find(other), other.size(), atlas);
    std::ofstream(dir + "/edited.json") << t;
    const auto r = run_atlas_cli({"distances", "--task", dir + "/edited.json", "-o", dir + "/edited_r.json"});
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Catch::Contains("is not the one the task was planned for"));
    CHECK_FALSE(fs::exists(dir + "/edited_r.json"));
  }
  // into its own atlas it merges
  CHECK(run_atlas_cli({"distances", other, "--merge", dir + "/plan_other/r.json"}).status == 0);
  // a task whose atlas is not there: the task file named
  {
    std::string t = read_file(dir + "/plan_other/task_000.json");
    t.replace(t.find(other), other.size(), dir + "/gone.h5");
    std::ofstream(dir + "/gone.json") << t;
    const auto r = run_atlas_cli({"distances", "--task", dir + "/gone.json", "-o", dir + "/gone_r.json"});
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Catch::Contains(dir + "/gone.json: its atlas " + dir + "/gone.h5 is not found here"));
  }
  // options a mode does not use: usage errors, not ignored
  const std::string task = dir + "/plan_other/task_000.json", res = dir + "/plan_other/r.json";
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"distances", atlas, "--task", task, "-o", dir + "/x.json"},
           {"distances", "--task", task, "-o", dir + "/x.json", "--one-way"},
           {"distances", "--task", task, "-o", dir + "/x.json", "--batch", "3"},
           {"distances", "--task", task, "-o", dir + "/x.json", "--json"},
           {"distances", other, "--merge", res, "--json"},
           {"distances", other, "--merge", res, "--mds", "2"},
           {"distances", other, "--merge", res, "--shapes", "s000001"},
           {"distances", other, "--plan", "2", "-o", dir + "/p", "--json"},
           {"distances", other, "--plan", "2", "-o", dir + "/p", "--merge", res},
           {"distances", other, "-o", dir + "/x.json"}}) {
    const auto r = run_atlas_cli(args);
    INFO(args.back() << ": " << r.output);
    CHECK(r.status == 2);
  }
}

TEST_CASE("distances_in_atlas holds the atlas's lock for the whole run: a second writer is refused, no pair is lost",
          "[e2e][stats]") {
  const std::string dir = test::output_dir("stats_distances_lock");
  const std::string atlas = small_atlas(dir, 3);
  int batches = 0;
  {
    io::AtlasWriter other(atlas);  // another writer holds the atlas: refused before any pair is computed
    CHECK_THROWS_AS(pipeline::distances_in_atlas(atlas, {}, {}, 1, [&](const pipeline::DistancesProgress&) { ++batches; }),
                    io::AtlasBusy);
    CHECK(batches == 0);
  }
  // while it runs, nobody else can commit: from inside its progress (after a batch is committed)
  // a writer is refused, so the whole matrix it commits next cannot overwrite someone else's cells
  int refused = 0;
  const auto run = pipeline::distances_in_atlas(atlas, {}, {}, 1, [&](const pipeline::DistancesProgress&) {
    ++batches;
    try {
      io::AtlasWriter intruder(atlas);
    } catch (const io::AtlasBusy&) {
      ++refused;
    }
  });
  CHECK(run.computed == 3);
  CHECK(batches >= 1);
  CHECK(refused == batches);
  const auto stored = io::AtlasReader(atlas).distances();
  REQUIRE(stored);
  CHECK(stored->computed.cast<int>().sum() == 9);  // 3 x 3: the pairs both ways and the diagonal
}

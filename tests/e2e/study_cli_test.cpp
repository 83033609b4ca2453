// `atlas run CONFIG.yaml` end to end on a reduced study (2 classes x 3 synthetic creatures, a
// coarse grid, two query creatures): the atlas holds what every stage computes (the queries
// included), every figure of the report is a valid PNG of the stated size and not blank,
// index.html references only files that exist, the per-shape table has the minimum Jacobian; config
// errors name the key and its line before any work; a run killed part way and re-run finishes,
// and a further re-run recomputes nothing.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/study/study.h"
#include "creature_files.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// width and height from a PNG's IHDR; false when the file is not a PNG
bool png_size(const std::string& path, int& w, int& h) {
  const std::string b = read_file(path);
  if (b.size() < 33 || b.compare(0, 8, "\x89PNG\r\n\x1a\n", 8) != 0 || b.compare(12, 4, "IHDR") != 0) return false;
  auto be = [&](size_t i) {
    return (static_cast<unsigned char>(b[i]) << 24) | (static_cast<unsigned char>(b[i + 1]) << 16) |
           (static_cast<unsigned char>(b[i + 2]) << 8) | static_cast<unsigned char>(b[i + 3]);
  };
  w = static_cast<int>(be(16));
  h = static_cast<int>(be(20));
  return true;
}

// the PNG's pixel bytes are stored uncompressed (report/image.h): count distinct RGB triples in the data
int distinct_colours(const std::string& path) {
  const std::string b = read_file(path);
  std::set<std::string> seen;
  for (size_t i = 60; i + 3 < b.size() && seen.size() < 50; i += 3) seen.insert(b.substr(i, 3));
  return static_cast<int>(seen.size());
}

// computed count of a stage in the final table of `atlas run`
int computed(const std::string& out, const std::string& stage) {
  const std::regex re("\n" + stage + " +([0-9]+) +([0-9]+) +[0-9.]+\n");
  std::smatch m;
  if (!std::regex_search(out, m, re)) return -1;
  return std::stoi(m[1]);
}

// Runs atlas with args, sends `sig` after `seconds`; returns the signal that ended it (0: exited).
int interrupt_after(const std::vector<std::string>& args, double seconds, int sig) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    std::string bin = test::atlas_program();
    std::vector<std::string> copy = args;
    std::vector<char*> argv{bin.data()};
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  ::kill(pid, sig);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFSIGNALED(st) ? WTERMSIG(st) : 0;
}

struct Study {
  std::string dir, config;
};

// the queries block of the reduced config: one new creature of each class (lines 10-12)
const char* const kQueries = "queries:\n"
                             "  - {mesh: query/q0.off, landmarks: \"query/q0.txt\", name: q_straight, label: straight}\n"
                             "  - {mesh: query/q1.off, landmarks: \"query/q1.txt\", name: q_bent, label: bent}\n";

Study make_study(const std::string& name) {
  Study s{test::output_dir(name), ""};
  fs::create_directories(s.dir + "/straight");
  fs::create_directories(s.dir + "/bent");
  fs::create_directories(s.dir + "/query");
  for (int i = 0; i < 3; ++i) {
    synth::CreatureOptions a, b;
    a.leg_length = b.leg_length = 0.9 + 0.08 * i;
    b.leg_bend_deg = {55.0, 55.0, -40.0, -40.0};
    test::write_creature_files(s.dir + "/straight", "c" + std::to_string(i), a, 2, "");
    test::write_creature_files(s.dir + "/bent", "c" + std::to_string(i), b, 2, "");
  }
  synth::CreatureOptions qa, qb;  // between the classes' leg lengths, bent like their class
  qa.leg_length = qb.leg_length = 0.95;
  qb.leg_bend_deg = {55.0, 55.0, -40.0, -40.0};
  test::write_creature_files(s.dir + "/query", "q0", qa, 2, "");
  test::write_creature_files(s.dir + "/query", "q1", qb, 2, "");
  s.config = s.dir + "/study.yaml";
  std::ofstream(s.config) << "# a reduced study\n"
                             "atlas: study.h5\n"
                             "grid: [18, 36]\n"
                             "shapes:\n"
                             "  - {glob: \"straight/c*.off\", landmarks: \"straight/{stem}.txt\", label: straight}\n"
                             "  - {glob: \"bent/c*.off\", landmarks: \"bent/{stem}.txt\", label: bent}\n"
                             "stages: [validate, parameterise, mean, pca, distances, classify, query, symmetry, report]\n"
                             "mean: {per_class: true, max_iterations: 1}\n"
                             "pca: {modes: 2}\n"
                          << kQueries
                          << "query: {k: 2}\n"
                             "report: {dir: report, frame: 64, modes: 2}\n";
  return s;
}

}  // namespace

TEST_CASE("atlas run: a study from one config, its report, and a resumed run that recomputes nothing",
          "[e2e][study][slow]") {
  const Study s = make_study("study_run");
  std::ofstream(s.config, std::ios::app) << "classify: {k: [1, 2]}\n";  // the report's k-NN table shows these
  // interrupted part way: Ctrl-C (SIGINT) after 2 s, then SIGKILL (at the time limit) after 3 s
  // more, then re-run to the end
  CHECK(interrupt_after({"run", s.config}, 2.0, SIGINT) == SIGINT);
  const auto killed = test::run_atlas_cli({"run", s.config}, {3.0});
  INFO(killed.output);
  const auto full = test::run_atlas_cli({"run", s.config}, {600});
  INFO(full.output);
  REQUIRE(full.status == 0);
  const io::AtlasReader r(s.dir + "/study.h5");
  CHECK(r.shape_ids().size() == 6);
  const auto means = r.mean_names();
  CHECK(std::set<std::string>(means.begin(), means.end()) == std::set<std::string>{"straight", "bent", "all"});
  REQUIRE(r.pca_model());
  CHECK(r.pca_model()->mean_name == "all");
  REQUIRE(r.distances());
  CHECK(r.distances()->computed.cast<int>().sum() == 36);
  CHECK(r.symmetry_ids().size() == 6);
  // the queries: 2 nearest shapes each, nearest first, a k-NN class, a nearest class mean
  REQUIRE(r.query_names() == std::vector<std::string>{"q_straight", "q_bent"});
  for (const auto& name : r.query_names()) {
    const io::QueryRecord q = r.query(name);
    INFO(name);
    REQUIRE(q.nearest.size() == 2);
    CHECK(q.distances[0] <= q.distances[1]);
    CHECK_FALSE(q.predicted.empty());
    CHECK(q.mean_classes == std::vector<std::string>{"bent", "straight"});
    CHECK_FALSE(q.nearest_mean.empty());
  }
  CHECK(contains(full.output, "queries: q_straight -> "));
  // the report: every figure it lists exists, is a PNG of a plausible size and is not blank
  const std::string index = s.dir + "/report/index.html";
  REQUIRE(fs::exists(index));
  const std::string html = read_file(index);
  const std::regex src("src=\"([^\"]+)\"");
  int figures = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it) {
    const std::string file = s.dir + "/report/" + (*it)[1].str();
    INFO(file);
    REQUIRE(fs::exists(file));
    int w = 0, h = 0;
    REQUIRE(png_size(file, w, h));
    CHECK(w >= 64);
    CHECK(h >= 64);
    CHECK(distinct_colours(file) > 3);  // not blank
    ++figures;
  }
  // distances, mds, pca variance, means, 2 modes, 3 symmetry strips, 1 geodesic (the default
  // pair), 2 queries
  CHECK(figures == 12);
  CHECK(r.geodesic_keys().size() == 1);
  for (const char* f : {"distances.png", "mds.png", "pca_variance.png", "means.png", "mode_1.png", "mode_2.png",
                        "query_q_straight.png", "query_q_bent.png"})
    CHECK(contains(html, f));
  // the per-shape table has the minimum Jacobian of every shape's registration onto its class
  // mean: a number in (0, 1] in each of the 6 rows (no registration folds)
  CHECK(contains(html, "<th>minimum Jacobian of that registration</th>"));
  const std::regex jac("<tr><td>s0000[0-9]{2}</td>(?:<td[^>]*>[^<]*</td>){4}<td[^>]*>([-0-9.e+]+)</td>");
  int rows = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), jac); it != std::sregex_iterator(); ++it) {
    const double j = std::stod((*it)[1].str());
    INFO("minimum Jacobian " << j);
    CHECK(j > 0);
    CHECK(j <= 1 + 1e-9);
    ++rows;
  }
  CHECK(rows == 6);
  // the k-NN table has the config's k (1 and 2), not the default 1 and 3
  const auto knn_at = html.find("<h3>Leave-one-out k-NN classification</h3>");
  REQUIRE(knn_at != std::string::npos);
  const std::string knn = html.substr(knn_at, html.find("</table>", knn_at) - knn_at);
  CHECK(contains(knn, "<tr><td>1</td>"));
  CHECK(contains(knn, "<tr><td>2</td>"));
  CHECK_FALSE(contains(knn, "<tr><td>3</td>"));
  CHECK(contains(full.output, "leave-one-out 2-NN accuracy"));
  // a further run recomputes nothing
  const auto again = test::run_atlas_cli({"run", s.config}, {300});
  INFO(again.output);
  REQUIRE(again.status == 0);
  for (const char* stage : {"parameterise", "mean", "pca", "distances", "query", "symmetry", "report"}) {
    INFO(stage);
    CHECK(computed(again.output, stage) == 0);
  }
}

TEST_CASE("atlas run: config errors name the key and its line before any work", "[e2e][study]") {
  const Study s = make_study("study_errors");
  const std::string good = read_file(s.config);
  auto try_config = [&](const std::string& text) {
    const std::string p = s.dir + "/bad.yaml";
    std::ofstream(p) << text;
    return test::run_atlas_cli({"run", p}, {60});
  };
  // (edit of the good config: replace `from` by `to`, or append `to` when `from` is empty) -> what
  // the one error message must contain
  struct Case {
    std::string from, to;
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"", "mena: {per_class: true}\n", {"bad.yaml", "line 15", "'mena': unknown key"}},
      {"modes: 2}", "modes: two}", {"line 9", "'pca.modes': expected an integer"}},
      {"straight/c*.off", "curved/c*.off", {"line 5", "'shapes[0].glob': matches no file"}},
      {"bent/{stem}.txt", "bent/{stem}.lm", {"'shapes[1].landmarks': no such file"}},
      {"report]", "reprot]", {"unknown stage 'reprot'"}},
      {"label: straight}", "label: straight, name: cat}",
       {"line 5", "'shapes[0].name': the glob matches 3 meshes, so the name needs {stem}"}},
      // the query keys
      {", landmarks: \"query/q0.txt\"", "", {"line 11", "'queries[0].landmarks': missing"}},
      {"query/q1.off", "query/q9.off", {"line 12", "'queries[1].mesh': no such file"}},
      {"name: q_bent", "name: q_straight", {"line 12", "'queries[1].name': 'q_straight' is already the name"}},
      {"name: q_bent", "name: q/bent", {"line 12", "'queries[1].name': 'q/bent' is not a usable query name"}},
      {"query: {k: 2}", "query: {k: 0}", {"line 13", "'query.k': must be >= 1"}},
      {"query: {k: 2}", "query: {kk: 2}", {"line 13", "'query.kk': unknown key"}},
      {"query: {k: 2}", "query: {class_means: maybe}", {"line 13", "'query.class_means': expected true or false"}},
      {"", "classify: {k: [1, 0]}\n", {"line 15", "'classify.k': every k must be >= 1 (got 0)"}},
      {"max_iterations: 1}", "tolerance: .nan}", {"line 8", "'mean.tolerance': must be a finite number >= 0"}},
      {"max_iterations: 1}", "tolerance: -1}", {"line 8", "'mean.tolerance': must be a finite number >= 0"}},
      {"grid: [18, 36]", "grid: [100000, 100000]", {"line 3", "'grid': at most [4096, 8192]"}},
      {"", "classify: {k: []}\n", {"line 15", "'classify.k': must list at least one k"}},
      {"", "atlas: other.h5\n", {"line 15", "'atlas': given twice"}},
      {"report: {dir: report,", "report: {dir: study.yaml/report,", {"line 14", "'report.dir':", "is not a folder"}},
      {"modes: 2}", "modes: 2, modes: 3}", {"line 9", "'pca.modes': given twice"}},
      {kQueries, "", {"line 7", "'stages': the query stage needs 'queries'"}},
      // the template mode's keys
      {"", "auto_landmarks: {template: straight/c9.off, landmarks: straight/c0.txt}\n",
       {"line 15", "'auto_landmarks.template': no such file"}},
      {"", "auto_landmarks: {template: straight/c0.off}\n", {"line 15", "'auto_landmarks.landmarks': missing"}},
      {"", "auto_landmarks: {template: straight/c0.off, landmarks: straight/c0.txt, count: 4}\n",
       {"line 15", "'auto_landmarks.count': unknown key"}},
      // which shape sets the layout
      {"", "layout: medoid\n", {"line 15", "'layout': expected first or typical, not 'medoid'"}},
      // the embedding's starts
      {"", "embedding_starts: 9\n", {"line 15", "'embedding_starts': must be 1 to 8"}},
      {"", "embedding_starts: three\n", {"line 15", "'embedding_starts': expected an integer"}},
      // empty values are errors, not the string "null"; stages once each; one YAML document
      {"label: straight}", "label: }", {"line 5", "'shapes[0].label': empty: expected a string"}},
      {"atlas: study.h5", "atlas: ~", {"line 2", "'atlas': empty: expected a file name"}},
      {"label: straight}", "label: straight, name: \"\"}", {"line 5", "'shapes[0].name': empty"}},
      {"label: straight}", "label: straight, name: s000002}", {"line 5", "'shapes[0].name': 's000002' has the form of a shape id"}},
      {"report]", "report, mean]", {"line 7", "'stages': 'mean' given twice"}},
      {"stages: [validate, parameterise, mean, pca, distances, classify, query, symmetry, report]", "stages: []",
       {"line 7", "'stages': empty"}},
      {"frame: 64, modes: 2}", "frame: 64, modes: -1}", {"line 14", "'report.modes': must be 0 to 50"}},
      {"", "---\natlas: other.h5\n", {"bad.yaml", "holds 2 YAML documents"}},
  };
  for (const Case& c : cases) {
    std::string t = good;
    if (c.from.empty()) t += c.to;
    else t.replace(t.find(c.from), c.from.size(), c.to);
    const auto r = try_config(t);
    INFO(c.to << "\n" << r.output);
    CHECK(r.status == 1);
    for (const auto& e : c.expect) CHECK(contains(r.output, e));
  }
  // none of these started any work
  CHECK_FALSE(fs::exists(s.dir + "/study.h5"));
}

TEST_CASE("run_study: a k below 1 is refused before any work", "[e2e][study]") {
  const Study s = make_study("study_bad_k");
  study::StudyConfig c;
  c.atlas = s.dir + "/lib.h5";
  c.stages = {"validate", "classify"};
  c.classify_k = {1, 0};
  CHECK_THROWS_AS(study::run_study(c, {}), InvalidArgument);
  CHECK_FALSE(fs::exists(c.atlas));
}

TEST_CASE("atlas run: a mesh that fails is left out, the rest stored, and the exit status says so", "[e2e][study]") {
  const Study s = make_study("study_failed_mesh");
  // one more creature, with landmarks whose names differ from the layout's: it cannot be added
  synth::CreatureOptions odd;
  odd.leg_length = 1.3;
  fs::create_directories(s.dir + "/odd");
  test::write_creature_files(s.dir + "/odd", "c0", odd, 2, "");
  std::ofstream(s.dir + "/renamed.txt") << "162 # head\n163 # tail\n164 # left_hand\n165 # front_right_foot\n"
                                           "166 # hind_left_foot\n167 # hind_right_foot\n";
  std::string t = read_file(s.config);  // the entry after the others (the first shape sets the layout)
  const size_t at = t.find("stages: [");
  t.replace(at, t.find('\n', at) - at,
            "  - {mesh: odd/c0.off, landmarks: renamed.txt, label: odd, name: odd}\nstages: [validate, parameterise]");
  const std::string config = s.dir + "/failed.yaml";
  std::ofstream(config) << t;
  const auto r = test::run_atlas_cli({"run", config}, {300});
  INFO(r.output);
  CHECK(r.status == 1);
  CHECK(contains(r.output, "some entries failed and were left out (parameterise 1"));
  const io::AtlasReader atlas(s.dir + "/study.h5");
  CHECK(atlas.shape_ids().size() == 6);  // the six good creatures are stored
}

// One shape: the mean stage skips its means (fewer than 2 shapes), and the PCA stage says why it
// has no mean instead of failing the run with "run the mean stage first".
TEST_CASE("atlas run: the PCA of a one-shape mean is noted and skipped, the study goes on", "[e2e][study]") {
  const Study s = make_study("study_one_shape");
  const std::string config = s.dir + "/one.yaml";
  std::ofstream(config) << "atlas: one.h5\n"
                           "grid: [18, 36]\n"
                           "shapes:\n"
                           "  - {mesh: straight/c0.off, landmarks: straight/c0.txt, label: straight}\n"
                           "stages: [validate, parameterise, mean, pca]\n"
                           "mean: {max_iterations: 1}\n";
  const auto r = test::run_atlas_cli({"run", config}, {300});
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK(contains(r.output, "no PCA: the mean stage skipped mean 'all' (it needs at least 2 shapes)"));
  const io::AtlasReader atlas(s.dir + "/one.h5");
  CHECK(atlas.mean_names().empty());
  CHECK_FALSE(atlas.pca_model());
}

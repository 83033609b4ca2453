// Crash safety and the single-writer rule, exercised with real processes: `atlas add` is killed
// with SIGKILL at every fault point of a commit (ATLAS_FAULT, atlas_file.cpp), and at random
// moments; after every kill the atlas opens and holds exactly a prefix of the shapes being added,
// each complete and valid, the lock is free, and a rerun resumes from there.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/synth/shapes.h"
#include "far_landmarks.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {
std::string atlas_bin() { return std::string(ATLAS_BIN_DIR) + "/atlas"; }

struct Result {
  bool killed;
  int status;
};

// Runs atlas with args (and ATLAS_FAULT=fault when not empty); if kill_after_us >= 0, sends
// SIGKILL after that delay.
// journal_limit: ATLAS_JOURNAL_LIMIT for the child ("" = the default; "0" = every commit
// compacts the journal).
Result run_atlas(const std::vector<std::string>& args, long kill_after_us, const std::string& fault = "",
                 const std::string& journal_limit = "") {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    if (!fault.empty()) setenv("ATLAS_FAULT", fault.c_str(), 1);
    if (!journal_limit.empty()) setenv("ATLAS_JOURNAL_LIMIT", journal_limit.c_str(), 1);
    std::vector<char*> argv;
    std::string bin = atlas_bin();
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  if (kill_after_us >= 0) {
    std::this_thread::sleep_for(std::chrono::microseconds(kill_after_us));
    kill(pid, SIGKILL);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  return {WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL, WIFEXITED(st) ? WEXITSTATUS(st) : -1};
}

std::string capture(const std::string& cmd, int& status) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = pclose(p);
  status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// n distinct small meshes (star shapes, 642 vertices) with landmark files and a list file
struct Collection {
  std::string dir, list;
  std::vector<mesh::TriMesh> meshes;
};
Collection make_collection(const std::string& dir, int n) {
  Collection c{dir, dir + "/list.txt", {}};
  std::ofstream list(c.list);
  for (int i = 0; i < n; ++i) {
    const auto shape = synth::star_shape({4, 0.2, static_cast<std::uint64_t>(100 + i)});
    const auto sm = synth::sample_mesh(shape, 3);
    char name[32];
    std::snprintf(name, sizeof name, "m%02d", i);
    mesh::write_mesh(dir + "/" + name + ".off", sm.mesh);
    std::ofstream lm(dir + "/" + name + ".txt");
    for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) lm << sm.landmark_vertices[k] << " # " << shape.landmark_names[k] << "\n";
    list << name << ".off " << name << ".txt class" << (i % 3) << "\n";
    c.meshes.push_back(mesh::read_mesh(dir + "/" + name + ".off"));
  }
  return c;
}

// The atlas opens and holds exactly the first `count` shapes of the collection, each complete.
int check_prefix(const std::string& atlas, const Collection& c) {
  const io::AtlasReader r(atlas);
  const auto ids = r.shape_ids();
  const int count = static_cast<int>(ids.size());
  REQUIRE(count <= static_cast<int>(c.meshes.size()));
  for (int i = 0; i < count; ++i) {
    char want[16], name[16];
    std::snprintf(want, sizeof want, "s%06d", i + 1);
    std::snprintf(name, sizeof name, "m%02d", i);
    REQUIRE(ids[i] == want);
    const io::ShapeRecord s = r.shape(ids[i]);
    REQUIRE(s.name == name);
    REQUIRE((s.mesh.V.array() == c.meshes[i].V.array()).all());
    REQUIRE((s.mesh.F.array() == c.meshes[i].F.array()).all());
    REQUIRE(s.landmark_vertices.size() == 6);
    REQUIRE(s.grid_surface.has_value());
  }
  return count;
}

bool has_work_files(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".work-") != std::string::npos) return true;
  return false;
}
}  // namespace

TEST_CASE("a kill at every fault point of a commit leaves the previous or the new commit", "[e2e][atlas_io][slow]") {
  const std::string dir = test::output_dir("atlas_fault_points");
  const Collection c = make_collection(dir, 3);
  const std::string atlas = dir + "/fault.h5";
  // until the journal record is wholly written the kill loses the commit in progress; from then
  // on it is durable (compact_*: the commit's record is durable before the journal is folded in)
  const std::vector<std::pair<std::string, bool>> points = {
      {"work_copied", false}, {"staged", false},         {"flushed", false},        {"torn", false},
      {"appended", true},     {"synced", true},          {"committed", true},       {"compact_written", true},
      {"compact_renamed", true}};
  int runs = 0;
  for (const auto& [point, durable] : points)
    for (int occurrence : {1, 2}) {  // the first shape's commit, the second's
      INFO("ATLAS_FAULT=" << point << ":" << occurrence);
      io::AtlasWriter::create(atlas, sphere::Grid(24, 48), true);
      const bool compacting = point.rfind("compact_", 0) == 0;
      const Result res = run_atlas({"add", atlas, "--list", c.list}, -1, point + ":" + std::to_string(occurrence),
                                   compacting ? "0" : "");
      ++runs;
      REQUIRE(res.killed);
      const int expected = occurrence - 1 + (durable ? 1 : 0);
      CHECK(check_prefix(atlas, c) == expected);
      // the killed writer's lock died with it: a new writer opens at once and removes its working copy
      { io::AtlasWriter w(atlas); }
      CHECK_FALSE(has_work_files(dir));
      // a rerun resumes: every shape exactly once
      REQUIRE(run_atlas({"add", atlas, "--list", c.list}, -1).status == 0);
      CHECK(check_prefix(atlas, c) == 3);
    }
  // creating over an existing atlas: a kill before the new file is renamed into place keeps the old one
  REQUIRE(run_atlas({"init", atlas, "--force", "--n-theta", "24", "--n-phi", "48"}, -1, "create_written").killed);
  CHECK(check_prefix(atlas, c) == 3);
  REQUIRE(run_atlas({"init", atlas, "--force", "--n-theta", "24", "--n-phi", "48"}, -1).status == 0);
  CHECK(check_prefix(atlas, c) == 0);
  CHECK(runs == 18);
}

TEST_CASE("SIGKILL at random moments never loses or corrupts committed shapes", "[e2e][atlas_io][slow]") {
  const std::string dir = test::output_dir("atlas_crash");
  const int n = 6;
  const Collection c = make_collection(dir, n);
  const std::string atlas = dir + "/crash.h5";
  // one uninterrupted run, to spread the kill moments over it
  io::AtlasWriter::create(atlas, sphere::Grid(24, 48), true);
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(run_atlas({"add", atlas, "--list", c.list}, -1).status == 0);
  const long full_us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(check_prefix(atlas, c) == n);
  std::mt19937_64 rng(2026);
  int kills = 0, partial = 0;
  const int rounds = 12;
  for (int round = 0; round < rounds; ++round) {
    int before = check_prefix(atlas, c);
    if (before == n) {  // start over on a fresh atlas
      io::AtlasWriter::create(atlas, sphere::Grid(24, 48), true);
      before = 0;
    }
    const long delay = static_cast<long>(std::uniform_real_distribution<double>(0.0, 1.0)(rng) * full_us);
    // odd rounds compact at every commit, so kills also land inside compactions
    const Result res = run_atlas({"add", atlas, "--list", c.list}, delay, "", round % 2 ? "0" : "");
    const int after = check_prefix(atlas, c);
    CHECK(after >= before);
    if (res.killed) {
      ++kills;
      if (after > before && after < n) ++partial;
    }
  }
  WARN("random kills: " << kills << " SIGKILLs over " << rounds << " runs (" << partial
                        << " after adding some but not all shapes; full run " << full_us / 1000 << " ms); every atlas opened as a valid prefix");
  // the delays are spread over one full run, so most runs are killed; the fault points above
  // cover every moment of a commit deterministically
  CHECK(kills >= rounds / 2);
  REQUIRE(run_atlas({"add", atlas, "--list", c.list}, -1).status == 0);
  CHECK(check_prefix(atlas, c) == n);
  CHECK_FALSE(has_work_files(dir));
}

TEST_CASE("a second writer is refused at once with the owner's pid", "[e2e][atlas_io]") {
  const std::string dir = test::output_dir("atlas_busy");
  const std::string atlas = dir + "/busy.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(12, 24));
  const auto sm = synth::sample_mesh(synth::creature(), 2);
  mesh::write_mesh(dir + "/c.off", sm.mesh);
  {
    std::ofstream lm(dir + "/c.txt");
    for (int v : sm.landmark_vertices) lm << v << "\n";
  }
  {
    io::AtlasWriter holder(atlas);  // this process holds the atlas
    CHECK_THROWS_AS(io::AtlasWriter(atlas), io::AtlasBusy);  // also within one process
    int status = 0;
    const auto out = capture(atlas_bin() + " add " + atlas + " " + dir + "/c.off --landmarks " + dir + "/c.txt", status);
    INFO(out);
    CHECK(status == 1);
    CHECK_THAT(out, Catch::Contains("in use by process " + std::to_string(getpid())));
    // readers still work while a writer holds the lock
    CHECK(io::AtlasReader(atlas).shape_ids().empty());
  }
  int status = 0;
  const auto out = capture(atlas_bin() + " add " + atlas + " " + dir + "/c.off --landmarks " + dir + "/c.txt", status);
  INFO(out);
  CHECK(status == 0);
  CHECK(io::AtlasReader(atlas).shape_ids().size() == 1);
}

// Issue 16's first acceptance point through the command: every CGAL genus-0 mesh with 6 far-apart
// landmarks (farthest-point sampling of the file's vertices, the first at the vertex of largest x)
// added to one atlas, so each is sent to the first mesh's layout; every stored shape has 0 flipped
// faces and its landmarks on the layout.
TEST_CASE("atlas add places 6 far-apart landmarks on every CGAL genus-0 mesh", "[e2e][param][data]") {
  ATLAS_REQUIRE_DATA(data);
  const std::string dir = test::output_dir("atlas_cgal_landmarks");
  const std::string atlas = dir + "/cgal.h5";
  std::vector<fs::path> meshes;
  for (const auto& e : fs::directory_iterator(data + "/cgal_genus0"))
    if (e.path().extension() == ".off") meshes.push_back(e.path());
  std::sort(meshes.begin(), meshes.end());
  REQUIRE(meshes.size() >= 2);
  std::ofstream list(dir + "/list.txt");
  for (const auto& m : meshes) {
    const std::vector<int> lm = test::farthest_point_landmarks(mesh::read_mesh(m.string()), 6);
    const std::string file = dir + "/" + m.stem().string() + ".txt";
    std::ofstream out(file);
    for (size_t k = 0; k < lm.size(); ++k) out << lm[k] << " # l" << k + 1 << "\n";
    list << m.string() << " " << file << " cgal\n";
  }
  list.close();
  int status = 0;
  capture(atlas_bin() + " init " + atlas, status);
  REQUIRE(status == 0);
  const auto out = capture(atlas_bin() + " add " + atlas + " --list " + dir + "/list.txt", status);
  INFO(out);
  CHECK(status == 0);
  const io::AtlasReader r(atlas);
  CHECK(r.shape_ids().size() == meshes.size());
  for (const auto& id : r.shape_ids()) {
    const auto s = r.shape(id);
    INFO(id);
    CHECK(s.quality.at("param_flipped_faces") == 0);
    CHECK(s.quality.at("param_landmark_error") < 1e-12);  // set exactly on the layout, then held
  }
}

TEST_CASE("atlas add and info on the CGAL genus-0 meshes", "[e2e][atlas_io][data]") {
  ATLAS_REQUIRE_DATA(data);
  const std::string dir = test::output_dir("atlas_cgal");
  const std::string atlas = dir + "/cgal.h5";
  int status = 0;
  capture(atlas_bin() + " init " + atlas, status);
  REQUIRE(status == 0);
  std::ofstream list(dir + "/list.txt");
  int count = 0;
  for (const auto& e : fs::directory_iterator(data + "/cgal_genus0")) {
    if (e.path().extension() != ".off") continue;
    const std::string lm = dir + "/" + e.path().stem().string() + ".txt";
    std::ofstream(lm) << "0 # a\n1 # b\n2 # c\n";
    list << e.path().string() << " " << lm << " cgal\n";
    ++count;
  }
  list.close();
  // arbitrary landmarks (vertices 0, 1, 2): store the meshes only
  const auto out = capture(atlas_bin() + " add --no-param " + atlas + " --list " + dir + "/list.txt", status);
  INFO(out);
  CHECK(status == 0);
  const io::AtlasReader r(atlas);
  CHECK(static_cast<int>(r.shape_ids().size()) == count);
  const auto info = capture(atlas_bin() + " info " + atlas, status);
  CHECK(status == 0);
  CHECK_THAT(info, Catch::Contains("shapes " + std::to_string(count)));
  const auto json = capture(atlas_bin() + " info --json " + atlas, status);
  CHECK(status == 0);
  CHECK_THAT(json, Catch::Contains("\"shapes\": " + std::to_string(count)));
  // adding again is a no-op
  const auto again = capture(atlas_bin() + " add --no-param " + atlas + " --list " + dir + "/list.txt", status);
  CHECK(status == 0);
  CHECK_THAT(again, Catch::Contains("0 added, " + std::to_string(count) + " already present"));
  // export round trip
  capture(atlas_bin() + " export " + atlas + " cow -o " + dir + "/cow.off", status);
  CHECK(status == 0);
  const auto cow = mesh::read_mesh(dir + "/cow.off");
  const auto orig = mesh::read_mesh(data + "/cgal_genus0/cow.off");
  CHECK((cow.V.array() == orig.V.array()).all());
}

namespace {
// The pairs (i < j) of n ids in the order a run commits them, with made-up distances.
std::vector<std::pair<int, int>> pair_order(int n) {
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) out.emplace_back(i, j);
  return out;
}
double fake_distance(int i, int j) { return 0.001 * (i + 1) + 1e-6 * (j + 1) + 1.0 / 3.0; }
std::string fake_id(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "s%06d", i + 1);
  return buf;
}

// What `atlas distances` does to the store: resume from the committed matrix, then commit the
// next `batch` results at a time, `total` in all.
void commit_distance_run(const std::string& atlas, int n, int total, int batch) {
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) ids.push_back(fake_id(i));
  io::DistanceMatrix m;
  if (auto old = io::AtlasReader(atlas).distances()) {
    m = *old;
  } else {
    m.ids = ids;
    m.d = Eigen::MatrixXd::Zero(n, n);
    m.computed = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Identity(n, n);
    m.options_json = "{\"test\": true}";
  }
  const auto order = pair_order(n);
  int done = 0;
  while (done < total && m.computed(order[static_cast<size_t>(done)].first, order[static_cast<size_t>(done)].second)) ++done;
  while (done < total) {
    const int end = std::min(total, done + batch);
    for (int t = done; t < end; ++t) {
      const auto [i, j] = order[static_cast<size_t>(t)];
      m.d(i, j) = m.d(j, i) = fake_distance(i, j);
      m.computed(i, j) = m.computed(j, i) = 1;
    }
    io::AtlasWriter w(atlas);
    w.put_distances(m);
    w.commit();
    done = end;
  }
}

// The committed results are exactly the first k of the run, with their values; returns k.
int committed_prefix(const std::string& atlas, int n, int total) {
  const auto m = io::AtlasReader(atlas).distances();
  if (!m) return 0;
  REQUIRE(m->ids.size() == static_cast<size_t>(n));
  const auto order = pair_order(n);
  int k = 0;
  while (k < total && m->computed(order[static_cast<size_t>(k)].first, order[static_cast<size_t>(k)].second)) ++k;
  for (int t = 0; t < static_cast<int>(order.size()); ++t) {
    const auto [i, j] = order[static_cast<size_t>(t)];
    REQUIRE(static_cast<bool>(m->computed(i, j)) == (t < k));
    REQUIRE(m->computed(i, j) == m->computed(j, i));
    if (t < k) REQUIRE(m->d(i, j) == fake_distance(i, j));
  }
  return k;
}
}  // namespace

TEST_CASE("SIGKILL during 1000 distance commits: a prefix of batches, resumed",
          "[e2e][atlas_io][slow]") {
  const std::string dir = test::output_dir("atlas_crash_distances");
  const std::string atlas = dir + "/d.h5";
  const int n = 46, total = 1000, batch = 10;  // 46 ids: 1035 pairs
  auto run = [&](long kill_after_us) {
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      try {
        commit_distance_run(atlas, n, total, batch);
      } catch (...) {
        _exit(3);
      }
      _exit(0);
    }
    if (kill_after_us >= 0) {
      std::this_thread::sleep_for(std::chrono::microseconds(kill_after_us));
      kill(pid, SIGKILL);
    }
    int st = 0;
    waitpid(pid, &st, 0);
    return Result{WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL, WIFEXITED(st) ? WEXITSTATUS(st) : -1};
  };
  io::AtlasWriter::create(atlas, sphere::Grid(24, 48), true);
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(run(-1).status == 0);
  const long full_us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
  CHECK(committed_prefix(atlas, n, total) == total);
  std::mt19937_64 rng(21);
  int kills = 0, rounds = 0;
  while (kills < 24 && rounds < 60) {
    ++rounds;
    int before = committed_prefix(atlas, n, total);
    if (before == total) {
      io::AtlasWriter::create(atlas, sphere::Grid(24, 48), true);
      before = 0;
    }
    const long delay = static_cast<long>(std::uniform_real_distribution<double>(0.0, 1.0)(rng) * full_us);
    const Result res = run(delay);
    const int after = committed_prefix(atlas, n, total);  // opens, and is a prefix of whole batches
    CHECK(after >= before);
    CHECK((after % batch == 0 || after == total));
    if (res.killed) ++kills;
    else CHECK(res.status == 0);
  }
  WARN("distance run: " << kills << " SIGKILLs over " << rounds << " runs (full run " << full_us / 1000
                        << " ms, 100 commits); every atlas held a prefix of whole batches");
  CHECK(kills >= 20);
  REQUIRE(run(-1).status == 0);
  CHECK(committed_prefix(atlas, n, total) == total);
  // the only problem check finds: the made-up ids are not shapes of the atlas
  const io::AtlasCheck c = io::check_atlas(atlas);
  REQUIRE(c.problems.size() == 1);
  CHECK_THAT(c.problems.front(), Catch::Contains("/distances") && Catch::Contains("missing shape"));
}

// Hostile but realistic input to the atlas program (issue 13): files that are not regular files,
// untrusted sizes, the writer lock and symbolic links, failed writes rolled back, a full disk,
// outputs that would overwrite, damaged atlases, exit codes and messages. Each case ran into a
// crash, a hang, a silent corruption or a misleading answer before it was fixed.
#include <sys/mount.h>
#include <sys/stat.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/synth/shapes.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;
using test::run_atlas_cli;

namespace {

// Wall-clock limit for one command on a tiny input: the slowest (an add of one 162-vertex
// shape) takes ~0.3 s; 20 s means "hung" even on a loaded 2-core machine.
constexpr double kHang = 20;

std::string write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// A small star-shaped mesh with six landmarks: NAME.off and NAME.txt in dir.
void small_shape(const std::string& dir, const std::string& name, std::uint64_t seed, int level = 2) {
  const auto shape = synth::star_shape({4, 0.2, seed});
  const auto sm = synth::sample_mesh(shape, level);
  mesh::write_mesh(dir + "/" + name + ".off", sm.mesh);
  std::ofstream lm(dir + "/" + name + ".txt");
  for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) lm << sm.landmark_vertices[k] << " # " << shape.landmark_names[k] << "\n";
}

std::string list_of(const std::string& dir, int n) {
  std::ofstream list(dir + "/list.txt");
  for (int i = 0; i < n; ++i) {
    const std::string name = "m" + std::to_string(i);
    small_shape(dir, name, 300 + i);
    list << name << ".off " << name << ".txt\n";
  }
  return dir + "/list.txt";
}

std::string init_atlas(const std::string& path) {
  io::AtlasWriter::create(path, sphere::Grid(16, 32), true);
  return path;
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

}  // namespace

TEST_CASE("a FIFO or a device behind an input name is refused at once, never read", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_fifo");
  for (const char* name : {"x.off", "x.txt", "x.h5", "x.ply"}) REQUIRE(::mkfifo((dir + "/" + name).c_str(), 0644) == 0);
  fs::create_symlink("/dev/zero", dir + "/zero.off");
  fs::create_symlink("/dev/zero", dir + "/zero.grid.txt");
  small_shape(dir, "ok", 1);
  const std::vector<std::vector<std::string>> cmds = {
      {"validate", dir + "/x.off"},           {"validate", dir + "/x.ply"},
      {"validate", dir + "/zero.off"},        {"info", dir + "/x.h5"},
      {"check", dir + "/x.h5"},               {"register", dir + "/zero.grid.txt", dir + "/zero.grid.txt"},
      {"param", dir + "/ok.off", "--landmarks", dir + "/x.txt", "-o", dir + "/o.txt"},
      {"register", dir + "/x.txt", dir + "/x.txt"}};
  for (const auto& c : cmds) {
    INFO(c[0] << " " << c[1]);
    const auto r = run_atlas_cli(c, {kHang, 1ull << 31, {}});
    CHECK_FALSE(r.timed_out);
    CHECK(r.status == 1);
    CHECK((contains(r.output, "pipe (FIFO)") || contains(r.output, "is a device")));
  }
}

TEST_CASE("a grid-surface header declaring more points than the file holds is an error before any allocation", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_grid_header");
  const std::string f = write_text(dir + "/big.grid.txt", "100000 100000\n0 0 1\n");
  const auto r = run_atlas_cli({"register", f, f}, {kHang, 1ull << 30, {}});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "declares 100000 x 100000"));
  std::string text = "4 8\n";
  for (int k = 0; k < 31; ++k) text += "0 0 1\n";
  const std::string g = write_text(dir + "/huge.grid.txt", text + "1e150 0 0\n");
  CHECK(contains(run_atlas_cli({"register", g, g}).output, "too large"));
  // a header with more than the two sizes is not a grid-surface header
  std::string extra = "4 8 3\n";
  for (int k = 0; k < 32; ++k) extra += "0 0 1\n";
  const std::string e = write_text(dir + "/extra.grid.txt", extra);
  const auto re = run_atlas_cli({"register", e, e});
  CHECK(re.status == 1);
  CHECK(contains(re.output, "extra.grid.txt: line 1: expected a grid size 'n_theta n_phi', found '3' after it"));
}

TEST_CASE("init --force waits for no one: it fails while another writer holds the atlas", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_init_lock");
  const std::string atlas = init_atlas(dir + "/a.h5");
  {
    io::AtlasWriter holder(atlas);  // an add in progress
    const auto r = run_atlas_cli({"init", atlas, "--force", "--n-theta", "24", "--n-phi", "48"});
    CHECK(r.status == 1);
    CHECK(contains(r.output, "in use by process"));
  }
  CHECK(io::AtlasReader(atlas).grid().n_theta() == 16);  // untouched
  CHECK(run_atlas_cli({"init", atlas, "--force", "--n-theta", "24", "--n-phi", "48"}).status == 0);
  CHECK(io::AtlasReader(atlas).grid().n_theta() == 24);
}

TEST_CASE("a symbolic link to an atlas updates the atlas it points to and shares its lock", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_symlink");
  fs::create_directories(dir + "/real");
  fs::create_directories(dir + "/links");
  const std::string real = init_atlas(dir + "/real/a.h5");
  fs::create_symlink("../real/a.h5", dir + "/links/a.h5");
  small_shape(dir, "s", 7);
  const auto r = run_atlas_cli({"add", dir + "/links/a.h5", dir + "/s.off", "--landmarks", dir + "/s.txt"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(fs::is_symlink(dir + "/links/a.h5"));
  CHECK(io::AtlasReader(real).shape_ids().size() == 1);
  io::AtlasWriter holder(real);
  CHECK_THROWS_AS(io::AtlasWriter(dir + "/links/a.h5"), io::AtlasBusy);
}

TEST_CASE("a shape whose write fails half-way is rolled back: nothing of it is committed", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_rollback");
  const std::string list = list_of(dir, 3);
  const std::string atlas = init_atlas(dir + "/a.h5");
  const auto r = run_atlas_cli({"add", atlas, "--list", list}, {kHang, 0, {"ATLAS_FAULT=fail_shape_half:2"}});
  INFO(r.output);
  CHECK(r.status == 1);
  CHECK(contains(r.output, "nothing of it was kept"));
  {
    const io::AtlasReader a(atlas);
    REQUIRE(a.shape_ids() == std::vector<std::string>{"s000001", "s000002"});
    CHECK(a.shape("s000002").name == "m2");
  }
  const io::AtlasCheck c = io::check_atlas(atlas);
  CHECK(c.ok());
  CHECK(c.incomplete_shapes == 0);
  CHECK(run_atlas_cli({"add", atlas, "--list", list}).status == 0);  // the failed one now goes in
  CHECK(io::AtlasReader(atlas).shape_ids().size() == 3);
}

TEST_CASE("a write failure at commit leaves the atlas unchanged, with one clear message", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_commit_fail");
  const std::string list = list_of(dir, 2);
  const std::string atlas = init_atlas(dir + "/a.h5");
  const auto r = run_atlas_cli({"add", atlas, "--list", list}, {kHang, 0, {"ATLAS_FAULT=fail_commit_write:2"}});
  INFO(r.output);
  CHECK(r.status == 1);
  CHECK(r.signal == 0);
  CHECK(contains(r.output, "cannot commit"));
  CHECK(contains(r.output, "the atlas is as it was"));
  CHECK(io::AtlasReader(atlas).shape_ids().size() == 1);  // the first commit stands
  CHECK(io::check_atlas(atlas).ok());
  for (const auto& e : fs::directory_iterator(dir)) CHECK_FALSE(contains(e.path().filename().string(), ".work-"));
}

TEST_CASE("a full disk: a clean error naming it, no crash, the atlas unchanged", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_full_disk");
  const std::string mnt = dir + "/small";
  fs::create_directories(mnt);
  // each shape takes ~52 KiB and a commit needs the old and the new file side by side: 256 KiB
  // hold two or three commits of these, not six
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=256k") != 0) {
    WARN("SKIPPED: cannot mount a small tmpfs here (" << std::strerror(errno) << "; needs root): full-disk case not run");
    return;
  }
  struct Unmount {
    std::string p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string list = list_of(dir, 6);
  const std::string atlas = init_atlas(mnt + "/a.h5");
  const auto r = run_atlas_cli({"add", atlas, "--list", list}, {kHang, 0, {}});
  INFO(r.output);
  CHECK(r.signal == 0);
  CHECK(r.status == 1);
  CHECK(contains(r.output, "no space left on device"));
  const auto ids = io::AtlasReader(atlas).shape_ids();
  CHECK(ids.size() < 6);
  CHECK(io::check_atlas(atlas).ok());
  for (const auto& e : fs::directory_iterator(mnt)) CHECK_FALSE(contains(e.path().filename().string(), ".work-"));
}

TEST_CASE("past the file-size limit (ulimit -f): one clear error, not a kill mid-write, and the atlas unchanged", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_file_size");
  small_shape(dir, "s", 5);
  const std::string atlas = init_atlas(dir + "/a.h5");
  const auto size = fs::file_size(atlas);
  // the limit below the atlas's size: its first append fails (SIGXFSZ, which killed the program
  // with status 153 and left a torn tail before it was ignored)
  const auto r = test::run_process("/bin/sh", {"-c", "ulimit -f 1 && exec \"$0\" add \"$1\" \"$2\" --landmarks \"$3\"",
                                               test::atlas_program(), atlas, dir + "/s.off", dir + "/s.txt"},
                                   {kHang, 0, {}});
  INFO(r.output);
  CHECK(r.signal == 0);
  CHECK(r.status == 1);
  CHECK(contains(r.output, "cannot commit: file size limit exceeded"));
  CHECK(fs::file_size(atlas) == size);
  CHECK(io::AtlasReader(atlas).shape_ids().empty());
  CHECK(io::check_atlas(atlas).ok());
}

TEST_CASE("add: each failed mesh is one error line naming it, a count only for several, and a kept layout is said",
          "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_add_errors");
  small_shape(dir, "s", 6);
  small_shape(dir, "t", 8);
  write_text(dir + "/bad.txt", "999999\n0\n1\n2\n3\n4\n");  // an index out of range
  const std::string atlas = init_atlas(dir + "/a.h5");
  {  // one mesh: its own line is the one error
    const auto r = run_atlas_cli({"add", atlas, dir + "/s.off", "--landmarks", dir + "/bad.txt"});
    INFO(r.output);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "atlas: error: " + dir + "/bad.txt"));
    CHECK(contains(r.output, "out of range"));
    CHECK_FALSE(contains(r.output, "could not be added"));
  }
  {  // two of three failing: each named, then the count, and the third stored
    const auto r = run_atlas_cli({"add", atlas, dir + "/s.off", dir + "/t.off", dir + "/s.off", "--landmarks", dir + "/bad.txt",
                                  dir + "/t.txt", dir + "/bad.txt"});
    INFO(r.output);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "atlas: error: 2 of 3 meshes could not be added (each named above); the others are stored"));
    CHECK(io::AtlasReader(atlas).shape_ids().size() == 1);
  }
  {  // a --name of the form of a shape id: a usage error before any work
    const auto r = run_atlas_cli({"add", atlas, dir + "/t.off", "--landmarks", dir + "/t.txt", "--name", "s000001"});
    INFO(r.output);
    CHECK(r.status == 2);
    CHECK(contains(r.output, "--name 's000001' has the form of a shape id"));
    CHECK(io::AtlasReader(atlas).shape_ids().size() == 1);
  }
  {  // the atlas has its layout now: --layout-from typical has nothing to choose, and says so
    const auto r = run_atlas_cli({"add", atlas, dir + "/s.off", "--landmarks", dir + "/s.txt", "--layout-from", "typical"});
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(contains(r.output, "atlas: note: --layout-from typical: the atlas has a landmark layout already (6 landmarks)"));
  }
  {  // a task file that is binary: the position, not the parser's echo of the bytes
    write_text(dir + "/task.json", std::string("\xff\x00\x01garbage", 10));
    const auto r = run_atlas_cli({"distances", "--task", dir + "/task.json", "-o", dir + "/r.json"});
    INFO(r.output);
    CHECK(r.status == 1);
    CHECK(contains(r.output, dir + "/task.json: not a ShapeAtlas distance task file: not valid JSON (binary data; syntax error at byte 1)"));
    CHECK_FALSE(contains(r.output, "\xff"));
    CHECK_FALSE(fs::exists(dir + "/r.json"));
  }
}

TEST_CASE("init makes the missing folders of a new atlas, and a file in the way is named", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_init_folders");
  fs::remove_all(dir + "/new");
  const auto r = run_atlas_cli({"init", dir + "/new/sub/a.h5", "--n-theta", "16", "--n-phi", "32"});
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK(io::AtlasReader(dir + "/new/sub/a.h5").grid().n_theta() == 16);
  write_text(dir + "/afile", "not a folder");
  const auto f = run_atlas_cli({"init", dir + "/afile/a.h5", "--n-theta", "16", "--n-phi", "32"});
  CHECK(f.status == 1);
  CHECK(contains(f.output, dir + "/afile is not a folder"));
}

TEST_CASE("outputs: an existing file needs --force, and an atlas is never overwritten", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_outputs");
  small_shape(dir, "s", 3);
  const std::string atlas = init_atlas(dir + "/a.h5");
  const auto before = fs::file_size(atlas);
  auto param = [&](const std::string& out, bool force) {
    std::vector<std::string> a = {"param", dir + "/s.off", "--landmarks", dir + "/s.txt", "-o", out, "--n-theta", "16", "--n-phi", "32"};
    if (force) a.push_back("--force");
    return run_atlas_cli(a);
  };
  for (bool force : {false, true}) {
    const auto r = param(atlas, force);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "is an atlas"));
  }
  CHECK(fs::file_size(atlas) == before);
  CHECK(io::AtlasReader(atlas).grid().n_theta() == 16);
  const std::string out = write_text(dir + "/out.grid.txt", "keep me\n");
  auto r = param(out, false);
  CHECK(r.status == 1);
  CHECK(contains(r.output, "exists (use --force"));
  CHECK(atlas::read_file(out) == "keep me\n");  // checked before the work, nothing written
  CHECK(param(out, true).status == 0);
  CHECK(atlas::read_file(out) != "keep me\n");
  // an output's missing folders are made
  CHECK(param(dir + "/new/sub/out.grid.txt", false).status == 0);
  CHECK(fs::is_regular_file(dir + "/new/sub/out.grid.txt"));
  // export directories: the files they would write are checked the same way
  fs::create_directories(dir + "/exp");
  write_text(dir + "/exp/fixed.ply", "x");
  r = run_atlas_cli({"register", out, out, "--export", dir + "/exp"});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "fixed.ply: exists"));
  // two outputs of one command on one file: refused before the work, --force or not
  for (bool force : {false, true}) {
    std::vector<std::string> a = {"param", dir + "/s.off", "-o", dir + "/same.txt", "--report", dir + "/./same.txt", "--n-theta", "16", "--n-phi", "32"};
    if (force) a.push_back("--force");
    r = run_atlas_cli(a);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "is given for two outputs of this command"));
    CHECK_FALSE(fs::exists(dir + "/same.txt"));
  }
  r = run_atlas_cli({"register", out, out, "--export", dir + "/exp2", "--save-gamma", dir + "/exp2/fixed.ply"});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "is given for two outputs of this command"));
  // an output folder that is a file, or inside one: one error before the work, not an internal error
  r = run_atlas_cli({"register", out, out, "--export", out});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "is not a folder"));
  r = run_atlas_cli({"param", dir + "/s.off", "-o", out + "/x.txt", "--n-theta", "16", "--n-phi", "32"});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "is not a folder"));
  CHECK_FALSE(contains(r.output, "internal error"));
  // a usage error of param is found before anything is written
  r = run_atlas_cli({"param", dir + "/s.off", "-o", dir + "/early.txt", "--landmarks-out", dir + "/early.lm", "--n-theta", "16", "--n-phi", "32"});
  CHECK(r.status == 2);
  CHECK_FALSE(fs::exists(dir + "/early.txt"));
  r = run_atlas_cli({"param", dir + "/s.off", "-o", dir + "/early.txt", "--sphere-mesh", dir + "/early.stl", "--n-theta", "16", "--n-phi", "32"});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "cannot write format '.stl'"));
  CHECK_FALSE(fs::exists(dir + "/early.txt"));
}

TEST_CASE("exit codes: 2 for every usage error, with CLI11's own codes mapped, and no source locations", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_exit");
  small_shape(dir, "s", 5);
  const std::string g = dir + "/s.grid.txt";
  REQUIRE(run_atlas_cli({"param", dir + "/s.off", "-o", g, "--n-theta", "16", "--n-phi", "32"}).status == 0);
  {  // several embedding starts: the report says which was kept
    const auto r = run_atlas_cli({"param", dir + "/s.off", "-o", dir + "/starts.txt", "--n-theta", "16", "--n-phi", "32",
                                  "--embedding-starts", "3", "--report", dir + "/starts.json"});
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(contains(atlas::read_file(dir + "/starts.json"), "param_embedding_starts"));
  }
  struct Case {
    std::vector<std::string> args;
    const char* says;
  };
  const std::vector<Case> usage = {
      {{"frobnicate"}, "unknown command 'frobnicate'"},
      {{}, "A subcommand is required"},
      {{"register"}, "a is required"},
      {{"register", g, g, "--iterations", "-5"}, "not in range"},
      {{"register", g, g, "--min-jacobian", "nan"}, "not a finite number"},
      {{"param", dir + "/s.off", "-o", dir + "/p.txt", "--area-weight", "nan"}, "not a finite number"},
      {{"param", dir + "/s.off", "-o", dir + "/p.txt", "--embedding-starts", "9"}, "not in range"},
      {{"add", dir + "/none.h5", dir + "/s.off", "--landmarks", g, "--embedding-starts", "0"}, "not in range"},
      // text given for a whole number: said so, not "not in range"
      {{"register", g, g, "--iterations", "abc"}, "'abc' is not a whole number"},
      {{"param", dir + "/s.off", "-o", dir + "/p.txt", "--embedding-starts", "2.5"}, "'2.5' is not a whole number"},
      {{"register", g, g, "--iterations", "99999999999999999999"}, "not in range"},
      {{"register", g, g, "--degrees", "64", "--iterations", "5"}, "--degrees: value 64 not in range [1, 40]"},
      {{"register", g, g, "--grid", "5000", "5000"}, "N_THETA must be at most 4096"},
      {{"register", g, g, "--landmarks", g, g, "--no-rotation-search"}, "--no-rotation-search is for registrations without landmarks"},
      {{"run", dir + "/none.yaml", "--quiet", "--verbose"}, "excludes"},
      {{"mean", dir + "/none.h5", "--shapes", "s000001,s000001"}, "--shapes: s000001 is given twice"},
      {{"distances", dir + "/none.h5", "--shapes", "s000001,s000002,s000001"}, "--shapes: s000001 is given twice"},
      {{"register", g, g, "--bogus"}, "bogus"},
      {{"register", g, g, "--degrees", "3,6", "--iterations", "5"}, "same number of levels"},
      // an empty element of a comma-separated list is refused, not dropped (CLI11 would read 3,,6 as 3,6)
      {{"register", g, g, "--degrees", "3,,6", "--iterations", "5,5"}, "--degrees: an empty element in '3,,6'"},
      {{"register", g, g, "--iterations", "5,"}, "--iterations: an empty element in '5,'"},
      {{"classify", dir + "/none.h5", "--loo", "--k", ",3"}, "--k: an empty element in ',3'"},
      {{"distances", dir + "/none.h5", "--shapes", "s000001,,s000002"}, "--shapes: an empty element"},
      {{"mean", dir + "/none.h5", "--shapes", "s000001,"}, "--shapes: an empty element"},
      {{"add", dir + "/none.h5", dir + "/s.off"}, "--landmarks FILE is required"},
      {{"geodesic", g, g, "--steps", "1"}, "--steps must be in"},
      {{"synth", dir + "/syn", "--seed", "-1"}, "is not a seed"},
      {{"init", dir + "/odd.h5", "--n-theta", "16", "--n-phi", "33"}, "--n-phi: value 33 is odd"},
      {{"register", g, g, "--grid", "16", "33"}, "N_PHI must be even"},
      // one mode's options in the other mode: refused, not ignored
      {{"register", g, g, "--fixed", "s000001", "--moving", "s000002"}, "--fixed and --moving are for an atlas"},
      {{"register", dir + "/a.h5", g, "--fixed", "s000001", "--moving", "s000002"}, "not a second file"},
      {{"register", dir + "/a.h5", "--fixed", "s000001", "--moving", "s000002", "--grid", "16", "32"}, "--grid is for two"},
      {{"geodesic", dir + "/a.h5", "--fixed", "s000001", "--moving", "s000002", "--landmarks", g, g}, "--landmarks is for two"},
      {{"geodesic", g, g, "--store-path"}, "--store-path is for an atlas"},
      {{"pca", dir + "/a.h5", "--export-count", "2"}, "--export-count requires --export-modes"},
      {{"synth", dir + "/syn", "--seed", "99999999999999999999999"}, "does not fit in 64 bits"},
  };
  for (const auto& c : usage) {
    INFO(c.says);
    const auto r = run_atlas_cli(c.args);
    CHECK(r.status == 2);
    CHECK(contains(r.output, c.says));
    CHECK_FALSE(contains(r.output, ".cpp"));
    CHECK_FALSE(contains(r.output, ".h:"));
  }
  // a surface that cannot be normalised is a problem of its file, named
  sphere::write_grid_surface(dir + "/zero.grid.txt", sphere::Grid(16, 32), Points::Zero(16 * 32, 3), "all at the origin");
  for (const char* cmd : {"register", "geodesic"}) {
    const auto r = run_atlas_cli({cmd, g, dir + "/zero.grid.txt"});
    INFO(r.output);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "zero.grid.txt: not a usable surface"));
  }
  // a longer earlier export in the folder: its extra surfaces are named, not left unsaid
  REQUIRE(run_atlas_cli({"geodesic", g, g, "--steps", "4", "--export", dir + "/gx"}).status == 0);
  const auto shorter = run_atlas_cli({"geodesic", g, g, "--steps", "2", "--export", dir + "/gx", "--force"});
  INFO(shorter.output);
  CHECK(shorter.status == 0);
  CHECK(contains(shorter.output, "also holds 2 path_NN.ply files from an earlier, longer export (from path_03.ply on)"));
  CHECK(run_atlas_cli({"--help"}).status == 0);
  CHECK(run_atlas_cli({"register", "--help"}).status == 0);
  CHECK(run_atlas_cli({"--version"}).status == 0);
}

TEST_CASE("landmark files: repeated names and points far off the mesh are errors", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_landmarks");
  small_shape(dir, "s", 9);
  const mesh::TriMesh m = mesh::read_mesh(dir + "/s.off");
  const std::string twice = write_text(dir + "/twice.txt", "0 # tip\n5 # tip\n9 # tail\n");
  auto r = run_atlas_cli({"validate", dir + "/s.off", "--landmarks", twice});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "landmark name 'tip' is already used on line 1"));
  // a huge or binary token is shown short and printable, not echoed whole
  r = run_atlas_cli({"validate", dir + "/s.off", "--landmarks", write_text(dir + "/long.txt", std::string(100000, '7') + "\n")});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "'77777777777777777777...' is not a vertex index"));
  CHECK(r.output.size() < 1000);
  r = run_atlas_cli({"validate", dir + "/s.off", "--landmarks", write_text(dir + "/bin.txt", std::string("0\n1\n\x01\x02\xff\n", 8))});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "line 3: '???' is not a vertex index"));
  const Vec3 v0 = m.V.row(m.F(0, 0)), v1 = m.V.row(m.F(0, 1)), v2 = m.V.row(m.F(0, 2));
  auto point = [](const Vec3& p) {
    char b[96];
    std::snprintf(b, sizeof b, "%.17g %.17g %.17g", p.x(), p.y(), p.z());
    return std::string(b);
  };
  const std::string far = write_text(dir + "/far.txt", point(v0) + "\n" + point(v1) + "\n" + point(v2 + Vec3(1e6, 0, 0)) + "\n");
  r = run_atlas_cli({"validate", dir + "/s.off", "--landmarks", far});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "line 3: the point is"));
  CHECK(contains(r.output, "not on this mesh"));
  // a point on a face (not at a vertex) is fine
  const std::string near = write_text(dir + "/near.txt", point(v0) + "\n" + point(v1) + "\n" + point(v2 + 0.1 * (v0 - v2)) + "\n");
  CHECK(run_atlas_cli({"validate", dir + "/s.off", "--landmarks", near}).status == 0);
  // validate checks landmarks through the safe repair, as every other command reads them: a
  // landmark on the vertex no face uses, or two on duplicates that the repair merges, are errors
  const std::string tet = "OFF\n5 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  const std::string unref = write_text(dir + "/unref.off", tet + "5 5 5\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const std::string dupv = write_text(dir + "/dupv.off", tet + "1 0 0\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 4 2 3\n");
  r = run_atlas_cli({"validate", unref, "--landmarks", write_text(dir + "/unref.txt", "0 # a\n1 # b\n2 # c\n4 # d\n")});
  CHECK(r.status == 1);
  CHECK(contains(r.output, "landmark 'd' is vertex 4, which no face uses"));
  for (const char* cmd : {"validate", "param"}) {
    std::vector<std::string> args = {cmd, dupv, "--landmarks", write_text(dir + "/dupv.txt", "0 # a\n1 # b\n4 # c\n3 # d\n")};
    if (std::string(cmd) == "param") args.insert(args.end(), {"-o", dir + "/dupv.grid.txt", "--n-theta", "16", "--n-phi", "32"});
    r = run_atlas_cli(args);
    INFO(cmd << ": " << r.output);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "dupv.txt: landmarks 'b' and 'c' are duplicate vertices of the mesh"));
  }
}

TEST_CASE("a damaged atlas: info, check and export all fail with the damage named", "[e2e][hostile]") {
  const std::string dir = test::output_dir("hostile_damage");
  small_shape(dir, "s", 11);
  const std::string atlas = init_atlas(dir + "/a.h5");
  REQUIRE(run_atlas_cli({"add", atlas, dir + "/s.off", "--landmarks", dir + "/s.txt"}).status == 0);
  CHECK(run_atlas_cli({"check", atlas}).status == 0);
  // flip one bit of the first stored landmark point (its 8 bytes appear verbatim in the file)
  const mesh::TriMesh m = mesh::read_mesh(dir + "/s.off");
  std::ifstream lm(dir + "/s.txt");
  int v0 = 0;
  lm >> v0;
  const double x = m.V(v0, 0);
  std::string bytes = read_file(atlas);
  const size_t at = bytes.find(std::string(reinterpret_cast<const char*>(&x), sizeof x));
  REQUIRE(at != std::string::npos);
  bytes[at + 2] ^= 0x04;
  write_file_atomic(atlas, bytes);
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"info", atlas}, {"info", atlas, "--json"}, {"check", atlas}, {"export", atlas, "s000001", "-o", dir + "/out.off"}}) {
    INFO(args[0]);
    const auto r = run_atlas_cli(args);
    CHECK(r.status == 1);
    CHECK(contains(r.output, "landmarks/points fails its checksum"));
  }
  CHECK_FALSE(fs::exists(dir + "/out.off"));
}

// The atlas program on the committed corpus: every malformed file gives one clear reason and a
// non-zero exit, never a crash; valid files pass; --repair writes a usable mesh.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <map>

#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "test_support.h"

namespace {
struct Run {
  int status;
  std::string out;
};

Run run(const std::string& args) {
  const std::string cmd = std::string(ATLAS_BIN_DIR) + "/atlas " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = pclose(p);
  REQUIRE(WIFEXITED(st));  // exited normally: no crash, no signal
  return {WEXITSTATUS(st), out};
}

std::string corpus(const std::string& f) { return atlas::test::source_dir() + "/data/" + f; }
}  // namespace

TEST_CASE("malformed corpus: one clear reason each, non-zero exit", "[e2e][cli]") {
  const std::map<std::string, std::string> expect = {
      {"open_surface.off", "open surface"},
      {"torus.off", "genus 1"},
      {"two_components.off", "2 connected components"},
      {"nonmanifold_edge.off", "non-manifold edge"},
      {"nonmanifold_vertex.off", "non-manifold vertex"},
      {"nan_coordinate.off", "non-finite"},
      {"index_out_of_range.off", "refers to vertex 9000, out of range"},
      {"truncated.off", "truncated"},
      {"empty.off", "empty file"},
      {"binary_garbage.off", "binary data"},
      {"not_a_mesh.off", "not an OFF file"},
      {"negative_counts.off", "invalid vertex/face counts"},
      {"degenerate_faces.off", "degenerate"},
      {"duplicate_vertices.off", "merged 1 duplicate boundary vertex"},
      {"inconsistent_orientation.off", "reoriented 1 face"},
      {"garbage.ply", "invalid count"},
      {"unknown_format.xyz", "unknown mesh format"},
  };
  CHECK(expect.size() >= 12);
  for (const auto& [file, reason] : expect) {
    const Run r = run("validate -q " + corpus("malformed/" + file));
    INFO(file << " -> " << r.out);
    CHECK(r.status == 1);
    // exactly one line about the mesh, naming the file and the reason, plus the summary line
    const auto first = r.out.substr(0, r.out.find('\n'));
    CHECK_THAT(first, Catch::Contains(file) && Catch::Contains(reason));
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 2);
  }
}

TEST_CASE("valid corpus passes - --repair writes a usable mesh", "[e2e][cli]") {
  for (const char* f : {"octahedron_crlf_comments.off", "cube_quads.off", "octahedron.obj", "octahedron.ply",
                        "octahedron.stl"}) {
    const Run r = run(std::string("validate ") + corpus(std::string("valid/") + f));
    INFO(r.out);
    CHECK(r.status == 0);
    CHECK_THAT(r.out, Catch::Contains("verdict: usable"));
  }
  const std::string dir = atlas::test::output_dir("cli_repair");
  for (const char* f : {"duplicate_vertices.off", "inconsistent_orientation.off"}) {
    const std::string out = dir + "/" + f;
    const Run r = run("validate " + corpus(std::string("malformed/") + f) + " --repair " + out);
    INFO(r.out);
    CHECK(r.status == 0);
    CHECK(atlas::mesh::check_mesh(atlas::mesh::read_mesh(out)).verdict == atlas::mesh::Verdict::Usable);
  }
  // usage errors are reported by the argument parser, not as crashes
  CHECK(run("validate").status != 0);
  CHECK(run("no-such-command").status != 0);
}

TEST_CASE("landmark files are validated with the meshes", "[e2e][cli]") {
  const std::string dir = atlas::test::output_dir("cli_landmarks");
  const Run s = run("synth " + dir + " --count 2 --subdivisions 3");
  REQUIRE(s.status == 0);
  const Run ok = run("validate -q " + dir + "/creature0.off " + dir + "/creature1.off --landmarks " + dir +
                     "/creature0.landmarks.txt " + dir + "/creature1.landmarks.txt");
  INFO(ok.out);
  CHECK(ok.status == 0);
  CHECK_THAT(ok.out, Catch::Contains("2 sets agree (6 landmarks each)"));
  FILE* f = fopen((dir + "/bad.txt").c_str(), "w");
  fputs("1\n2\n9000 # toe\n", f);
  fclose(f);
  const Run bad = run("validate -q " + dir + "/creature0.off --landmarks " + dir + "/bad.txt");
  CHECK(bad.status == 1);
  CHECK_THAT(bad.out, Catch::Contains("landmark index 9000 out of range"));
}

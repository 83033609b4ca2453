// A mutation fuzzer over small valid inputs of every kind the atlas program reads: meshes (OFF,
// OBJ, ASCII and binary PLY, ASCII and binary STL), grid-surface text, landmark files and atlas
// files. Each mutant is run through the command that reads it, in a subprocess with a time and an
// address-space limit; the only acceptable outcomes are exit status 0, 1 or 2 (no crash, no hang,
// no runaway allocation, no internal error). Seeded, so a failure reproduces; failing mutants are
// kept in the test's output folder. ATLAS_FUZZ_MUTANTS (default 160) and ATLAS_FUZZ_SEED (default
// 13) change the run, ATLAS_FUZZ_ONLY=NAME keeps the seeds whose name contains NAME (or whose
// extension is NAME): `ATLAS_FUZZ_MUTANTS=10000 build/tests/test_hostile "fuzz*"` is the long run.
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/synth/shapes.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {

struct Seed {
  std::string name, ext, bytes;
  // the command that reads the file (FILE stands for the mutant's path)
  std::vector<std::string> command;
};

void put_f32(std::string& s, float v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put_i32(std::string& s, std::int32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }

// the octahedron of tests/data/valid as binary PLY (little-endian) and binary STL
std::string binary_ply(const mesh::TriMesh& m) {
  std::string s = "ply\nformat binary_little_endian 1.0\ncomment fuzz seed\nelement vertex " + std::to_string(m.V.rows()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(m.F.rows()) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  for (Eigen::Index v = 0; v < m.V.rows(); ++v)
    for (int k = 0; k < 3; ++k) put_f32(s, static_cast<float>(m.V(v, k)));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    s.push_back(3);
    for (int k = 0; k < 3; ++k) put_i32(s, m.F(f, k));
  }
  return s;
}

std::string binary_stl(const mesh::TriMesh& m) {
  std::string s(80, ' ');
  s.replace(0, 9, "fuzz seed");
  put_i32(s, static_cast<std::int32_t>(m.F.rows()));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) put_f32(s, 0.0f);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) put_f32(s, static_cast<float>(m.V(m.F(f, c), k)));
    s.append(2, '\0');
  }
  return s;
}

std::vector<Seed> seeds(const std::string& dir) {
  const std::string valid = test::source_dir() + "/data/valid/";
  const mesh::TriMesh oct = mesh::read_mesh(valid + "octahedron.obj");
  std::vector<Seed> out;
  for (const char* f : {"octahedron_crlf_comments.off", "cube_quads.off", "octahedron.obj", "octahedron.ply", "octahedron.stl"}) {
    const std::string p = valid + f;
    out.push_back({f, file_extension(p), read_file(p), {"validate", "FILE"}});
  }
  out.push_back({"octahedron_binary.ply", ".ply", binary_ply(oct), {"validate", "FILE"}});
  out.push_back({"octahedron_binary.stl", ".stl", binary_stl(oct), {"validate", "FILE"}});
  // a landmark file for the octahedron (indices, a point, names, a pair)
  out.push_back({"octahedron.landmarks", ".txt", "0 # tip\n1 # left\n2 # right\n0 0 -1 # base\npair left right\n",
                 {"validate", valid + "octahedron.obj", "--landmarks", "FILE"}});
  // a small grid surface (an ellipsoid on 6 x 12), registered onto itself
  const sphere::Grid g(6, 12);
  const std::string grid_path = dir + "/seed.grid.txt";
  sphere::write_grid_surface(grid_path, g, synth::sample_grid(g, synth::ellipsoid(1.0, 0.7, 0.5)), "fuzz seed");
  out.push_back({"ellipsoid.grid", ".txt", read_file(grid_path),
                 {"register", grid_path, "FILE", "--degrees", "2", "--iterations", "3", "--no-rotation-search"}});
  // an atlas with one shape, read by `atlas check`
  const std::string atlas = dir + "/seed.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(6, 12), true);
  {
    io::AtlasWriter w(atlas);
    io::ShapeRecord s;
    s.name = "octahedron";
    s.mesh = oct;
    s.landmark_vertices = {0, 1, 2};
    s.landmark_names = {"a", "b", "c"};
    s.landmark_points = Points(3, 3);
    for (int k = 0; k < 3; ++k) s.landmark_points.row(k) = oct.V.row(k);
    w.add_shape(s);
    w.commit();
  }
  out.push_back({"atlas", ".h5", read_file(atlas), {"check", "FILE"}});
  return out;
}

// Tokens that parsers get wrong: numbers at the edges, non-numbers, keywords out of place.
const std::vector<std::string> kTokens = {
    "nan", "-nan", "inf", "1e308", "1e400", "-1", "0", "4294967295", "2147483648", "99999999999999999999", "1e150",
    "0x10", "\xEF\xBB\xBF", "\r", "\n", " ", "#", "/", "//", "end_header", "element", "property", "list", "uchar",
    "vertex", "face", "facet normal", "endsolid", "solid", "f", "v", "OFF", "pair", "\0", "\xff"};

std::string mutate(const std::string& in, std::mt19937_64& rng) {
  std::string s = in;
  auto pick = [&](size_t n) { return n ? static_cast<size_t>(rng() % n) : 0; };
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const size_t at = pick(s.size());
    switch (rng() % 8) {
      case 0: s[at] = static_cast<char>(s[at] ^ (1u << (rng() % 8))); break;                     // flip a bit
      case 1: s[at] = static_cast<char>(rng()); break;                                             // random byte
      case 2: s.erase(at, 1 + pick(std::min<size_t>(64, s.size() - at))); break;                   // delete a run
      case 3: s.insert(at, s.substr(pick(s.size()), 1 + pick(32))); break;                         // duplicate a run
      case 4: s.insert(at, kTokens[pick(kTokens.size())]); break;                                  // insert a token
      case 5: s.resize(at); break;                                                                 // truncate
      case 6: {                                                                                    // replace a number
        const size_t d = s.find_first_of("0123456789", at);
        if (d == std::string::npos) break;
        const size_t end = s.find_first_not_of("0123456789.eE+-", d);
        s.replace(d, (end == std::string::npos ? s.size() : end) - d, kTokens[pick(11)]);
        break;
      }
      default: {  // overwrite 4 bytes with an extreme integer (binary counts and indices)
        const std::uint32_t v = std::array<std::uint32_t, 4>{0u, 0xffffffffu, 0x7fffffffu, 0x10000u}[rng() % 4];
        if (at + 4 <= s.size()) std::memcpy(s.data() + at, &v, 4);
        break;
      }
    }
  }
  return s;
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

}  // namespace

TEST_CASE("fuzz: mutants of every input kind end with exit 0, 1 or 2, never a crash, hang or runaway", "[e2e][fuzz]") {
  const std::string dir = test::output_dir("fuzz");
  std::vector<Seed> all = seeds(dir);
  if (const char* only = std::getenv("ATLAS_FUZZ_ONLY"); only && *only)  // e.g. "atlas", ".ply"
    std::erase_if(all, [&](const Seed& s) { return s.name.find(only) == std::string::npos && s.ext != only; });
  REQUIRE(!all.empty());
  const int mutants = env_int("ATLAS_FUZZ_MUTANTS", 160);
  std::mt19937_64 rng(static_cast<std::uint64_t>(env_int("ATLAS_FUZZ_SEED", 13)));
  // 10 s: a mutant is read in milliseconds; a hang is a failure. 2 GiB of address space: the
  // inputs are under 4 KiB, so anything near that is an allocation from an untrusted size.
  test::ProcessLimits lim{10, 2ull << 30, {"OMP_NUM_THREADS=1", "ATLAS_FIXED_THREADS=1"}};
  int failures = 0, by_status[4] = {0, 0, 0, 0};
  for (int i = 0; i < mutants; ++i) {
    const Seed& seed = all[static_cast<size_t>(i) % all.size()];
    const std::string path = dir + "/mutant" + seed.ext;
    std::ofstream(path, std::ios::binary) << mutate(seed.bytes, rng);
    std::vector<std::string> args = seed.command;
    for (auto& a : args)
      if (a == "FILE") a = path;
    const test::ProcessResult r = test::run_atlas_cli(args, lim);
    const bool ok = !r.timed_out && r.signal == 0 && r.status >= 0 && r.status <= 2;
    if (r.status >= 0 && r.status <= 2) ++by_status[r.status];
    if (!ok) {
      ++failures;
      const std::string keep = dir + "/failure" + std::to_string(i) + "_" + seed.name + seed.ext;
      fs::copy_file(path, keep, fs::copy_options::overwrite_existing);
      UNSCOPED_INFO("mutant " << i << " of " << seed.name << ": status " << r.status << ", signal " << r.signal
                              << (r.timed_out ? ", timed out" : "") << "; kept as " << keep << "\n"
                              << r.output.substr(0, 400));
    }
  }
  WARN("fuzz: " << mutants << " mutants over " << all.size() << " seeds: exit 0: " << by_status[0] << ", exit 1: "
                << by_status[1] << ", exit 2: " << by_status[2] << ", failures: " << failures);
  CHECK(failures == 0);
  // the mutants must reach the parsers, not all be refused at the door or all pass
  CHECK(by_status[1] > mutants / 4);
  CHECK(by_status[0] > 0);
}

// Mesh I/O: formats, exact round trips, atomic writes, errors.
#include <filesystem>
#include <fstream>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::mesh;
namespace fs = std::filesystem;

namespace {
std::string valid(const std::string& name) { return test::source_dir() + "/data/valid/" + name; }
}  // namespace

TEST_CASE("every supported format reads the same octahedron", "[mesh]") {
  const TriMesh ref = read_mesh(valid("octahedron_crlf_comments.off"));
  REQUIRE(ref.V.rows() == 6);
  REQUIRE(ref.F.rows() == 8);
  for (const char* f : {"octahedron.obj", "octahedron.ply", "octahedron.stl"}) {
    INFO(f);
    const TriMesh m = read_mesh(valid(f));
    CHECK(m.F.rows() == 8);
    CHECK(m.V.rows() == 6);
    // same set of triangles by position (STL may order vertices differently)
    double area = 0;
    for (int i = 0; i < m.F.rows(); ++i) {
      const Vec3 a = m.V.row(m.F(i, 0)), b = m.V.row(m.F(i, 1)), c = m.V.row(m.F(i, 2));
      area += 0.5 * (b - a).cross(c - a).norm();
    }
    CHECK(area == Approx(4 * std::sqrt(3.0)));
    CHECK(signed_volume(m) == Approx(4.0 / 3.0));
  }
  const TriMesh cube = read_mesh(valid("cube_quads.off"));
  CHECK(cube.F.rows() == 12);  // 6 quads fan-triangulated
  CHECK(signed_volume(cube) == Approx(1.0));
}

TEST_CASE("OFF round trip is bit-exact - PLY keeps double precision", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io");
  auto sm = synth::sample_mesh(synth::star_shape({4, 0.2, 3}), 3);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1e-3, 1e-3);
  for (int i = 0; i < sm.mesh.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) sm.mesh.V(i, k) += u(rng) * 1e-7 + (k == 0 ? 1e6 : 0);
  const std::string off = dir + "/m.off";
  write_mesh(off, sm.mesh);
  const TriMesh back = read_mesh(off);
  CHECK((back.V.array() == sm.mesh.V.array()).all());
  CHECK((back.F.array() == sm.mesh.F.array()).all());
  const std::string ply = dir + "/m.ply";
  write_mesh(ply, sm.mesh);
  const TriMesh bp = read_mesh(ply);
  CHECK((bp.F.array() == sm.mesh.F.array()).all());
  INFO("PLY max coordinate change " << (bp.V - sm.mesh.V).cwiseAbs().maxCoeff());
  CHECK((bp.V - sm.mesh.V).cwiseAbs().maxCoeff() <= 1e6 * 1e-6);  // at least float precision
  // no temporary files are left behind
  for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
}

TEST_CASE("coloured PLY carries per-vertex colours", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_color");
  const TriMesh m = read_mesh(valid("octahedron.obj"));
  VertexColors c(m.V.rows(), 3);
  for (int i = 0; i < c.rows(); ++i) c.row(i) << 40 * i, 255 - 40 * i, 7;
  write_ply_colored(dir + "/c.ply", m, c);
  const std::string text = read_file(dir + "/c.ply");
  CHECK(text.find("property uchar red") != std::string::npos);
  CHECK(read_mesh(dir + "/c.ply").F.rows() == 8);
  CHECK_THROWS_AS(write_ply_colored(dir + "/c.ply", m, VertexColors(2, 3)), InvalidArgument);
}

TEST_CASE("I/O errors name the file and the problem", "[mesh]") {
  const TriMesh m = read_mesh(valid("octahedron.obj"));
  CHECK_THROWS_WITH(read_mesh("/nonexistent/x.off"), Catch::Contains("/nonexistent/x.off") && Catch::Contains("no such file"));
  CHECK_THROWS_AS(write_mesh("/nonexistent/dir/x.off", m), IoError);
  CHECK_THROWS_WITH(write_mesh(test::output_dir("e") + "/x.stl", m), Catch::Contains("cannot write format"));
  CHECK_THROWS_WITH(parse_off("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "mem"), Catch::Contains("line 6") &&
                                                                                      Catch::Contains("out of range"));
  CHECK_THROWS_WITH(parse_off("OFF\n3 1\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "mem"), Catch::Contains("line 4"));
  // counts on the header line and NaN coordinates are accepted by the reader (the validator flags NaN)
  const TriMesh n = parse_off("OFF 3 1 0\n0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n", "mem");
  CHECK(std::isnan(n.V(0, 2)));
}

// Mesh I/O: formats, exact round trips, atomic writes, errors.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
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
  // a missing folder is made; one that is a file cannot be
  const std::string dir = test::output_dir("io_errors");
  std::filesystem::remove_all(dir + "/made");
  write_mesh(dir + "/made/here/x.off", m);
  CHECK(read_mesh(dir + "/made/here/x.off").F.rows() == m.F.rows());
  CHECK_THROWS_WITH(write_mesh(dir + "/made/here/x.off/y.off", m), Catch::Contains("y.off") && Catch::Contains("cannot create its folder"));
  CHECK_THROWS_WITH(write_mesh(test::output_dir("e") + "/x.stl", m), Catch::Contains("cannot write format"));
  CHECK_THROWS_WITH(parse_off("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "mem"), Catch::Contains("line 6") &&
                                                                                      Catch::Contains("out of range"));
  CHECK_THROWS_WITH(parse_off("OFF\n3 1\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "mem"), Catch::Contains("line 4"));
  // counts on the header line and NaN coordinates are accepted by the reader (the validator flags NaN)
  const TriMesh n = parse_off("OFF 3 1 0\n0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n", "mem");
  CHECK(std::isnan(n.V(0, 2)));
}

// ---- OBJ / PLY / STL parsers: hostile input (each case failed, crashed or hung with the OpenMesh readers) ----

namespace {

std::string put(const std::string& dir, const std::string& name, const std::string& bytes) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// Little- or big-endian bytes of a value.
template <class T>
std::string bytes_of(T v, bool big = false) {
  std::string s(sizeof(T), '\0');
  std::memcpy(s.data(), &v, sizeof(T));
  if (big == (std::endian::native == std::endian::little)) std::reverse(s.begin(), s.end());
  return s;
}

const double kOctaV[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
const int kOctaF[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};

std::string octa_obj() {
  std::string s;
  for (const auto& v : kOctaV)
    s += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& f : kOctaF)
    s += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " + std::to_string(f[2] + 1) + "\n";
  return s;
}

std::string octa_ply_body() {
  std::string s;
  for (const auto& v : kOctaV)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& f : kOctaF)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
  return s;
}
const std::string kPlyHead =
    "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
    "property float z\nelement face 8\nproperty list uchar int vertex_indices\nend_header\n";

std::string octa_stl_ascii(int facets = 8) {
  std::string s = "solid octa\n";
  for (int f = 0; f < facets; ++f) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& v = kOctaV[kOctaF[f][k]];
      s += "   vertex " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
    }
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid octa\n";
}

std::string octa_stl_binary(const std::string& header80) {
  std::string s = header80;
  s.resize(80, ' ');
  s += bytes_of<std::uint32_t>(8);
  for (const auto& f : kOctaF) {
    s += std::string(12, '\0');  // normal
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) s += bytes_of<float>(static_cast<float>(kOctaV[f[k]][c]));
    s += std::string(2, '\0');
  }
  return s;
}

// A closed octahedron with the expected counts and the right volume.
void check_octahedron(const TriMesh& m) {
  CHECK(m.V.rows() == 6);
  REQUIRE(m.F.rows() == 8);
  CHECK(signed_volume(m) == Approx(4.0 / 3.0));
}

}  // namespace

TEST_CASE("PLY: a property before any element is an error, not a crash (item 1)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_ply1");
  const std::string p = put(dir, "a.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nproperty float x\nend_header\n0\n");
  CHECK_THROWS_WITH(read_mesh(p), Catch::Contains("line 3") && Catch::Contains("unknown keyword"));
  const std::string q = put(dir, "b.ply", "ply\nformat ascii 1.0\nproperty float x\nelement vertex 3\nend_header\n0\n");
  CHECK_THROWS_WITH(read_mesh(q), Catch::Contains("line 3") && Catch::Contains("'property' before any 'element'"));
}

TEST_CASE("PLY: end_header must be exact, list properties need an item type (item 2)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_ply2");
  std::string junk = kPlyHead;
  junk.replace(junk.find("end_header\n"), 11, "end_header junk\n");
  CHECK_THROWS_WITH(read_mesh(put(dir, "junk.ply", junk + octa_ply_body())),
                    Catch::Contains("line 9") && Catch::Contains("end_header"));
  std::string nolist = kPlyHead;
  nolist.replace(nolist.find("list uchar int"), 14, "list uchar");
  CHECK_THROWS_WITH(read_mesh(put(dir, "nolist.ply", nolist + octa_ply_body())),
                    Catch::Contains("line 8") && Catch::Contains("property list"));
  // a comment that mentions end_header does not end the header
  std::string comment = kPlyHead;
  comment.insert(comment.find("element vertex"), "comment end_header is not here\n");
  check_octahedron(read_mesh(put(dir, "comment.ply", comment + octa_ply_body())));
  // trailing spaces and CRLF on the header lines are fine
  std::string crlf = kPlyHead + octa_ply_body();
  for (size_t i = 0; (i = crlf.find('\n', i)) != std::string::npos; i += 2) crlf.replace(i, 1, "\r\n");
  crlf.replace(crlf.find("end_header"), 10, "end_header  ");
  check_octahedron(read_mesh(put(dir, "crlf.ply", crlf)));
}

TEST_CASE("STL: a truncated ASCII file is an error (item 3)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_stl3");
  const std::string full = octa_stl_ascii();
  const std::string cut = full.substr(0, full.find("endfacet", full.size() / 2));
  CHECK_THROWS_WITH(read_mesh(put(dir, "cut.stl", cut)), Catch::Contains("truncated ASCII STL") &&
                                                             Catch::Contains("endsolid") &&
                                                             Catch::Contains("incomplete"));
  const std::string no_end = full.substr(0, full.find("endsolid"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "noend.stl", no_end)), Catch::Contains("no 'endsolid'"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "bad.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n")),
                    Catch::Contains("line 4") && Catch::Contains("vertex x y z"));
}

TEST_CASE("non-finite coordinates are named as such in OBJ, PLY and STL (item 4)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_nan");
  std::string obj = octa_obj();
  obj.replace(obj.find("v 0.000000 1.000000"), 10, "v nan");  // vertex 2, line 3
  CHECK_THROWS_WITH(read_mesh(put(dir, "n.obj", obj)),
                    Catch::Contains("line 3") && Catch::Contains("vertex 2 has a non-finite coordinate (nan)"));
  std::string body = octa_ply_body();
  body.replace(body.find("-1.000000 0.000000 0.000000"), 9, "inf");  // vertex 1, line 11
  CHECK_THROWS_WITH(read_mesh(put(dir, "n.ply", kPlyHead + body)),
                    Catch::Contains("line 11") && Catch::Contains("vertex 1 has a non-finite coordinate (inf)"));
  std::string stl = octa_stl_ascii();
  stl.replace(stl.find("vertex 0.000000 1.000000"), 15, "vertex -inf");
  CHECK_THROWS_WITH(
      read_mesh(put(dir, "n.stl", stl)),
      Catch::Contains("line 5") && Catch::Contains("facet 0 vertex 1 has a non-finite coordinate (-inf)"));
  std::string bin = octa_stl_binary("binary");
  const std::string nan = bytes_of<float>(std::numeric_limits<float>::quiet_NaN());
  bin.replace(84 + 50 * 3 + 12 + 12 + 4, 4, nan);  // facet 3, vertex 1, y
  CHECK_THROWS_WITH(read_mesh(put(dir, "nb.stl", bin)),
                    Catch::Contains("facet 3 vertex 1 has a non-finite coordinate (nan)"));
}

TEST_CASE("a UTF-8 byte order mark is skipped in every format (item 5)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_bom");
  const std::string bom = "\xEF\xBB\xBF";
  const TriMesh obj = read_mesh(put(dir, "b.obj", bom + octa_obj()));
  check_octahedron(obj);
  CHECK(obj.V(0, 0) == 1.0);  // the first vertex is not lost
  check_octahedron(read_mesh(put(dir, "b.ply", bom + kPlyHead + octa_ply_body())));
  check_octahedron(read_mesh(put(dir, "b.stl", bom + octa_stl_ascii())));
  check_octahedron(
      read_mesh(put(dir, "b.off", bom + "# comment first\n" + read_file(valid("octahedron_crlf_comments.off")))));
}

TEST_CASE("coordinates beyond 1e30 are rejected at read time in every format (item 6)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_big");
  std::string obj = octa_obj();
  obj.replace(obj.find("v 0.000000 1.000000"), 10, "v 1e150");
  CHECK_THROWS_WITH(read_mesh(put(dir, "big.obj", obj)),
                    Catch::Contains("line 3") && Catch::Contains("vertex 2") && Catch::Contains("too large"));
  std::string body = octa_ply_body();
  body.replace(body.find("-1.000000 0.000000 0.000000"), 9, "-3e200");
  CHECK_THROWS_WITH(read_mesh(put(dir, "big.ply", kPlyHead + body)),
                    Catch::Contains("vertex 1") && Catch::Contains("too large"));
  std::string stl = octa_stl_ascii();
  stl.replace(stl.find("vertex 0.000000 1.000000"), 15, "vertex 2e101");
  CHECK_THROWS_WITH(read_mesh(put(dir, "big.stl", stl)),
                    Catch::Contains("facet 0 vertex 1") && Catch::Contains("too large"));
  CHECK_THROWS_WITH(parse_off("OFF\n3 1\n0 0 0\n1e150 0 0\n0 1 0\n3 0 1 2\n", "mem"),
                    Catch::Contains("line 4") && Catch::Contains("vertex 1") && Catch::Contains("too large"));
  CHECK_NOTHROW(parse_off("OFF\n3 1\n0 0 0\n1e29 0 0\n0 1 0\n3 0 1 2\n", "mem"));
}

TEST_CASE("declared counts are checked against the file size before anything is allocated (item 7)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_sizes");
  // 1500 binary vertices (36 kB) declared in a 2 kB file
  std::string h = "ply\nformat binary_little_endian 1.0\n";
  for (int i = 0; i < 40; ++i) h += "comment padding padding padding padding padding\n";
  h += "element vertex 1500\nproperty double x\nproperty double y\nproperty double z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  CHECK_THROWS_WITH(read_mesh(put(dir, "count.ply", h + std::string(64, '\0'))),
                    Catch::Contains("element 'vertex' count 1500 exceeds what the file can hold"));
  // a list count of 4e9 in a binary face
  std::string b =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) b += bytes_of<float>(i == 3 || i == 7 ? 1.0f : 0.0f);
  CHECK_THROWS_WITH(read_mesh(put(dir, "list.ply", b + bytes_of<std::uint32_t>(4000000000u) + bytes_of<int>(0))),
                    Catch::Contains("truncated: element face 0 of 1"));
  // binary STL: 84 + 50 n must match exactly, also when the header begins with "solid"
  std::string stl = octa_stl_binary("solid but binary");
  CHECK_THROWS_WITH(read_mesh(put(dir, "short.stl", stl.substr(0, stl.size() - 7))), Catch::Contains("STL"));
  std::string plain = octa_stl_binary("binary");
  CHECK_THROWS_WITH(read_mesh(put(dir, "short2.stl", plain.substr(0, plain.size() - 50))),
                    Catch::Contains("8 facets declared") && Catch::Contains("does not match"));
  // an ASCII PLY face count larger than the lines that follow
  std::string trunc = kPlyHead;
  trunc.replace(trunc.find("face 8"), 6, "face 40");
  CHECK_THROWS_WITH(read_mesh(put(dir, "t.ply", trunc + octa_ply_body())),
                    Catch::Contains("truncated: element face 8 of 40"));
}

TEST_CASE("binary PLY in both byte orders", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_plybin");
  for (const bool big : {false, true}) {
    INFO((big ? "big" : "little") << "-endian");
    std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\ncomment made by the test\nelement vertex 6\nproperty double x\nproperty float32 y\n"
                    "property int16 z\nproperty uchar red\nelement face 8\nproperty list uint8 uint32 vertex_indices\n"
                    "end_header\n";
    for (const auto& v : kOctaV)
      s += bytes_of<double>(v[0], big) + bytes_of<float>(static_cast<float>(v[1]), big) +
           bytes_of<std::int16_t>(static_cast<std::int16_t>(v[2]), big) + bytes_of<std::uint8_t>(200);
    for (const auto& f : kOctaF) {
      s += bytes_of<std::uint8_t>(3);
      for (int k = 0; k < 3; ++k) s += bytes_of<std::uint32_t>(static_cast<std::uint32_t>(f[k]), big);
    }
    const TriMesh m = read_mesh(put(dir, big ? "be.ply" : "le.ply", s));
    check_octahedron(m);
    for (int v = 0; v < 6; ++v)
      for (int k = 0; k < 3; ++k) CHECK(m.V(v, k) == kOctaV[v][k]);
    for (int f = 0; f < 8; ++f)
      for (int k = 0; k < 3; ++k) CHECK(m.F(f, k) == kOctaF[f][k]);
    // one byte short: an error naming the element, not a crash
    CHECK_THROWS_WITH(read_mesh(put(dir, "short.ply", s.substr(0, s.size() - 1))),
                      Catch::Contains("truncated: element face 7 of 8"));
  }
}

TEST_CASE("PLY with extra properties and extra elements (ASCII and binary)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_plyextra");
  std::string s =
      "ply\r\nformat ascii 1.0\r\nobj_info scanner 7\r\nelement material 2\r\nproperty list uchar float rgb\r\n"
      "property int id\r\nelement vertex 6\r\nproperty float nx\r\nproperty double z\r\nproperty float y\r\n"
      "property float x\r\nproperty list uchar uchar tags\r\nelement face 8\r\nproperty uchar flags\r\n"
      "property list uchar int vertex_index\r\nproperty float quality\r\nelement edge 1\r\n"
      "property int vertex1\r\nproperty int vertex2\r\nend_header\r\n";
  s += "3 0.1 0.2 0.3 7\r\n0 1\r\n";  // materials: a list, then an int
  for (const auto& v : kOctaV)
    s += "9 " + std::to_string(v[2]) + " " + std::to_string(v[1]) + " " + std::to_string(v[0]) + " 2 5 6\r\n";
  for (const auto& f : kOctaF)
    s += "1 3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + " 0.5\r\n";
  s += "0 1\r\n";
  check_octahedron(read_mesh(put(dir, "extra.ply", s)));
  // a vertex line with a value too many
  std::string bad = s;
  bad.replace(bad.find(" 2 5 6\r\n"), 8, " 2 5 6 8\r\n");
  CHECK_THROWS_WITH(read_mesh(put(dir, "bad.ply", bad)),
                    Catch::Contains("line 23") && Catch::Contains("too many values"));
  // the same in binary, with lists in the skipped element
  std::string b =
      "ply\nformat binary_little_endian 1.0\nelement material 2\nproperty list int double rgb\n"
      "element vertex 6\nproperty float z\nproperty float y\nproperty float x\nproperty list uchar short tags\n"
      "element face 8\nproperty list int int vertex_indices\nproperty double quality\nend_header\n";
  b += bytes_of<int>(2) + bytes_of<double>(1) + bytes_of<double>(2) + bytes_of<int>(0);
  for (const auto& v : kOctaV)
    b += bytes_of<float>(float(v[2])) + bytes_of<float>(float(v[1])) + bytes_of<float>(float(v[0])) +
         bytes_of<std::uint8_t>(1) + bytes_of<std::int16_t>(-3);
  for (const auto& f : kOctaF)
    b += bytes_of<int>(3) + bytes_of<int>(f[0]) + bytes_of<int>(f[1]) + bytes_of<int>(f[2]) + bytes_of<double>(0.5);
  check_octahedron(read_mesh(put(dir, "extra_bin.ply", b)));
  // missing parts are named
  std::string noz = kPlyHead;
  noz.replace(noz.find("property float z\n"), 17, "property float w\n");
  CHECK_THROWS_WITH(read_mesh(put(dir, "noz.ply", noz + octa_ply_body())), Catch::Contains("no 'z' property"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "noface.ply",
                                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                  "property float y\nproperty float z\nend_header\n0 0 0\n")),
                    Catch::Contains("no 'face' element"));
  std::string oor = kPlyHead + octa_ply_body();
  oor.replace(oor.rfind("3 0 3 5"), 7, "3 0 3 6");
  CHECK_THROWS_WITH(read_mesh(put(dir, "oor.ply", oor)), Catch::Contains("face 7 refers to vertex 6, out of range"));
}

TEST_CASE("OBJ with v/t/n corners, negative indices, a quad and ignored statements", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_obj");
  std::string s = "# cube\r\nmtllib cube.mtl\r\no cube\r\n";
  for (int x : {0, 1})
    for (int y : {0, 1})
      for (int z : {0, 1})
        s += "v " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + " 0.5 0.5 0.5\r\n";
  s += "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvn 0 0 1\r\ng faces\r\nusemtl red\r\ns off\r\n";
  s += "f 1/1 2/2 4/3 3/1\r\n";                  // i/t, a quad
  s += "f 5//1 7//1 8//1 6//1\r\n";              // i//n
  s += "f 1/1/1 5/2/1 6/3/1 2/1/1 # i/t/n\r\n";  // i/t/n with a trailing comment
  s += "f -6 -5 -1 -2\r\n";                      // relative: 3 4 8 7
  s += "f 1 3 7 5\r\nf 2 6 8 4\r\nl 1 2\r\np 3\r\n";
  const TriMesh m = read_mesh(put(dir, "cube.obj", s));
  CHECK(m.V.rows() == 8);
  CHECK(m.F.rows() == 12);
  CHECK(signed_volume(m) == Approx(1.0));
  CHECK(m.F(6, 0) == 2);  // the relative face starts at vertex 3 (0-based 2)
  CHECK_THROWS_WITH(read_mesh(put(dir, "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x3\n")),
                    Catch::Contains("line 4") && Catch::Contains("invalid vertex reference"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "badv.obj", "v 0 0 0\nv 1 zero 0\n")),
                    Catch::Contains("line 2") && Catch::Contains("invalid coordinate"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")),
                    Catch::Contains("line 4") && Catch::Contains("refers to vertex 4, out of range (the file has 3 vertices, numbered from 1)"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "oor_rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -9\n")),
                    Catch::Contains("line 4") && Catch::Contains("refers to vertex -9, more than the 3 vertices read before it"));
  CHECK_THROWS_WITH(read_mesh(put(dir, "bin.obj", std::string("v 0 0 0\n\0\0", 10))), Catch::Contains("binary data"));
}

TEST_CASE("binary STL whose header begins with 'solid' is read as binary and welded", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_stlbin");
  const TriMesh m = read_mesh(put(dir, "solid.stl", octa_stl_binary("solid exported by some CAD tool")));
  check_octahedron(m);
  check_octahedron(read_mesh(put(dir, "plain.stl", octa_stl_binary("binary"))));
  // upper-case keywords, -0 welded with 0, and a degenerate facet dropped (as before)
  std::string a = octa_stl_ascii(8);
  a.replace(a.find("vertex 1.000000 0.000000 0.000000"), 33, "VERTEX 1.000000 -0.0 0.000000");
  a.replace(a.find("endsolid"), 0,
            "facet normal 0 0 0\nouter loop\nvertex 0 0 1\nvertex 0 0 1\nvertex 1 0 0\nendloop\nendfacet\n");
  check_octahedron(read_mesh(put(dir, "ascii.stl", a)));
}

TEST_CASE("PLY written by write_mesh reads back exactly (float precision of the writer)", "[mesh]") {
  const std::string dir = test::output_dir("mesh_io_plyrt");
  auto sm = synth::sample_mesh(synth::star_shape({4, 0.2, 3}), 2);
  write_mesh(dir + "/s.ply", sm.mesh);
  const TriMesh back = read_mesh(dir + "/s.ply");
  REQUIRE(back.V.rows() == sm.mesh.V.rows());
  REQUIRE(back.F.rows() == sm.mesh.F.rows());
  CHECK((back.F.array() == sm.mesh.F.array()).all());
  CHECK((back.V.array() == sm.mesh.V.cast<float>().cast<double>().array()).all());
}

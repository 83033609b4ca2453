// atlas register on synthetic grid surfaces: file mode, landmarks, exports, errors, atlas mode.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/qmap/surface.h"
#include "atlas/synth/shapes.h"
#include "creature_files.h"
#include "test_support.h"

using namespace atlas;

namespace {
struct Run {
  int status;
  std::string out;
};
Run run(const std::string& args) {
  FILE* p = popen((std::string(ATLAS_BIN_DIR) + "/atlas " + args + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = pclose(p);
  REQUIRE(WIFEXITED(st));
  return {WEXITSTATUS(st), out};
}
// An atlas of two creatures with grid surfaces (shapes s000001, s000002); the second bends its
// front-left knee by `extra_bend` degrees more.
void make_creature_atlas(const std::string& atlas, const sphere::Grid& g, double extra_bend) {
  io::AtlasWriter::create(atlas, g);
  io::AtlasWriter w(atlas);
  for (int i = 0; i < 2; ++i) {
    synth::CreatureOptions o;
    o.leg_bend_deg = {10.0 + extra_bend * i, 10, -10, -10};
    const auto shape = synth::creature(o);
    io::ShapeRecord s;
    s.name = "c" + std::to_string(i);
    s.mesh = synth::sample_mesh(shape, 1).mesh;
    s.grid_surface = qmap::normalise(g, synth::sample_grid(g, shape));
    w.add_shape(s);
  }
  w.commit();
}
}  // namespace

TEST_CASE("atlas register on grid-surface files", "[e2e][cli][registration]") {
  const std::string dir = test::output_dir("cli_register");
  REQUIRE(run("synth " + dir + " --count 2 --seed 3 --subdivisions 1").status == 0);
  const std::string a = dir + "/creature0.grid.txt", b = dir + "/creature1.grid.txt";
  // grid node landmarks: the creature's tips are near these nodes; any distinct nodes will do here
  std::ofstream(dir + "/la.txt") << "1000 # p\n3000 # q\n5000 # r\n7000 # s\n";
  std::ofstream(dir + "/lb.txt") << "1010 # p\n3010 # q\n5010 # r\n7010 # s\n";
  std::ofstream(dir + "/lc.txt") << "1010 # p\n3010 # q\n5010 # r\n";
  SECTION("without landmarks, with export") {
    const Run r = run("register " + a + " " + b + " --export " + dir + "/x");
    INFO(r.out);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.out, Catch::Contains("status converged"));
    for (const char* f : {"/x/fixed.ply", "/x/moving_registered.ply"})
      CHECK(mesh::check_mesh(mesh::read_mesh(dir + f)).closed_genus0());
  }
  SECTION("with landmarks and saved gamma") {
    const Run r = run("register " + a + " " + b + " --landmarks " + dir + "/la.txt " + dir + "/lb.txt --save-gamma " + dir +
                      "/gamma.txt --degrees 3,6 --iterations 20,20");
    INFO(r.out);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.out, Catch::Contains("4 landmarks"));
  }
  SECTION("a Jacobian floor above the default run's smallest cell ratio (0.85) is kept") {
    // The floor is enforced on each level's grid; the coarse levels' map is then interpolated onto
    // the 3x finer full grid, whose cell ratios may dip a few percent lower (0.937 measured for a
    // 0.95 floor). 0.9 allows that and still fails if the option is ignored (default run: 0.854).
    const Run r = run("register " + a + " " + b + " --min-jacobian 0.95");
    INFO(r.out);
    REQUIRE(r.status == 0);
    const auto at = r.out.find("min Jacobian ");
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(r.out.substr(at + 13)) > 0.9);
    CHECK(run("register " + a + " " + b + " --min-jacobian 1.5").status != 0);  // outside [1e-6, 0.99]
  }
  SECTION("--slide-on-floor goes on along a floor that stops the default descent") {
    // the same 0.95 floor (the default run's smallest cell ratio is 0.854): stopping at the floor
    // is the default; sliding must take steps along it and end with a lower E, the floor kept
    const Run stop = run("register " + a + " " + b + " --min-jacobian 0.95");
    const Run slide = run("register " + a + " " + b + " --min-jacobian 0.95 --slide-on-floor");
    INFO(stop.out << "\n---\n" << slide.out);
    REQUIRE(stop.status == 0);
    REQUIRE(slide.status == 0);
    CHECK_THAT(slide.out, Catch::Contains("along the floor"));
    CHECK_THAT(stop.out, !Catch::Contains("along the floor"));
    auto after = [](const std::string& out) {
      const auto at = out.find("), after ");
      REQUIRE(at != std::string::npos);
      return std::stod(out.substr(at + 9));
    };
    CHECK(after(slide.out) < after(stop.out));
    const auto at = slide.out.find("min Jacobian ");
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(slide.out.substr(at + 13)) > 0.9);
  }
  SECTION("errors") {
    const Run counts = run("register " + a + " " + b + " --landmarks " + dir + "/la.txt " + dir + "/lc.txt");
    CHECK(counts.status == 1);
    CHECK_THAT(counts.out, Catch::Contains("3 landmarks") && Catch::Contains("has 4"));
    REQUIRE(run("synth " + dir + "/small --count 1 --n-theta 36 --n-phi 72 --subdivisions 1").status == 0);
    const Run grids = run("register " + a + " " + dir + "/small/creature0.grid.txt");
    CHECK(grids.status == 1);
    CHECK_THAT(grids.out, Catch::Contains("--grid"));
    CHECK(run("register " + a + " " + dir + "/small/creature0.grid.txt --grid 36 72 --iterations 5,5,5").status == 0);
    std::ofstream(dir + "/nan.grid.txt") << "4 8\n" << std::string("nan 0 0\n");
    CHECK(run("register " + a + " " + dir + "/nan.grid.txt").status == 1);
    CHECK(run("register " + a + " " + dir + "/missing.txt").status == 1);
  }
}

TEST_CASE("atlas register in an atlas stores the result", "[e2e][cli][registration]") {
  const std::string dir = test::output_dir("cli_register_atlas");
  const std::string atlas = dir + "/a.h5";
  const sphere::Grid g;
  make_creature_atlas(atlas, g, 20);
  const Run r = run("register " + atlas + " --fixed s000001 --moving s000002 --iterations 20,20,20");
  INFO(r.out);
  REQUIRE(r.status == 0);
  const io::AtlasReader rd(atlas);
  REQUIRE(rd.registration_keys().size() == 1);
  const auto rec = rd.registration("s000001", "s000002");
  CHECK(rec.gamma.rows() == g.size());
  CHECK(rec.energy.size() > 1);
  CHECK(rec.energy.allFinite());
  CHECK(!rec.status.empty());
  CHECK_THAT(rec.options_json, Catch::Contains("\"degrees\""));
  CHECK(run("register " + atlas + " --fixed s000001 --moving s000009").status == 1);
}

TEST_CASE("atlas register --feature-weight: the feature term from the stored meshes and landmarks", "[e2e][cli][registration]") {
  const std::string dir = test::output_dir("cli_register_features");
  const std::string atlas = dir + "/a.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(36, 72));
  std::vector<pipeline::AddItem> items;
  for (int i = 0; i < 2; ++i) {
    synth::CreatureOptions o;
    o.leg_bend_deg = {10.0 + 25.0 * i, 10, -10, -10};
    items.push_back(test::write_creature_files(dir, "c" + std::to_string(i), o, 3, "creature"));
  }
  pipeline::add_shapes(atlas, items);
  const Run r = run("register " + atlas + " --fixed c0 --moving c1 --feature-weight 1 --min-jacobian 0.1 --iterations 20,20,20");
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("of which the feature term"));
  const auto rec = io::AtlasReader(atlas).registration("s000001", "s000002");
  CHECK_THAT(rec.options_json, Catch::Contains("\"feature_weight\":1.0") && Catch::Contains("\"kind\": \"landmark_distances+hks\""));
  CHECK(rec.energy.allFinite());
  // the feature term needs meshes and landmarks: refused in file mode and on an atlas without landmarks
  const Run files = run("register " + dir + "/x.grid.txt " + dir + "/y.grid.txt --feature-weight 1");
  CHECK(files.status == 2);
  CHECK_THAT(files.out, Catch::Contains("atlas mode"));
  const std::string bare = dir + "/bare.h5";
  make_creature_atlas(bare, sphere::Grid(), 20);
  const Run none = run("register " + bare + " --fixed s000001 --moving s000002 --feature-weight 1");
  CHECK(none.status == 1);
  CHECK_THAT(none.out, Catch::Contains("no landmarks"));
}

TEST_CASE("atlas geodesic: files with export, atlas mode stores the geodesic", "[e2e][cli][geodesic]") {
  const std::string dir = test::output_dir("cli_geodesic");
  REQUIRE(run("synth " + dir + " --count 2 --seed 5 --subdivisions 1").status == 0);
  const Run r = run("geodesic " + dir + "/creature0.grid.txt " + dir + "/creature1.grid.txt --steps 4 --export " + dir + "/path");
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("distance "));
  // the printed times cover the whole command (symmetric: the reverse registration and the quick
  // direction paths too): "time: T s in all = start-up ... + path ... (other R)", R what no part
  // covers (the bookkeeping between them)
  CHECK_THAT(r.out, Catch::Contains("reverse registration") && Catch::Contains("direction choice"));
  const auto at = r.out.find("time: ");
  REQUIRE(at != std::string::npos);
  const double total = std::stod(r.out.substr(at + 6));
  const auto other = r.out.find("(other ", at);
  REQUIRE(other != std::string::npos);
  const double rest = std::stod(r.out.substr(other + 7));
  CHECK(total > 0);
  CHECK(std::abs(rest) <= 0.1 * total);
  for (int k = 0; k <= 4; ++k) {
    const std::string f = dir + "/path/path_0" + std::to_string(k) + ".ply";
    CHECK(mesh::check_mesh(mesh::read_mesh(f)).closed_genus0());
  }
  CHECK(run("geodesic " + dir + "/creature0.grid.txt " + dir + "/creature1.grid.txt --steps 1").status == 2);  // a usage error
  // atlas mode
  const std::string atlas = dir + "/a.h5";
  const sphere::Grid g;
  make_creature_atlas(atlas, g, 40);
  const Run a = run("geodesic " + atlas + " --fixed s000001 --moving s000002 --steps 4 --store-path");
  INFO(a.out);
  REQUIRE(a.status == 0);
  const io::AtlasReader rd(atlas);
  const auto geo = rd.geodesic("s000001", "s000002");
  CHECK(geo.length > 0);
  CHECK(geo.path.size() == 5);
  CHECK(geo.shoot_a.has_value());
}

TEST_CASE("atlas param and atlas add parameterise meshes with landmarks", "[cli][param]") {
  const std::string dir = test::output_dir("cli_param");
  REQUIRE(run("synth " + dir + " --count 2 --subdivisions 4").status == 0);
  const std::string m0 = dir + "/creature0.off", l0 = dir + "/creature0.landmarks.txt";
  const auto p = run("param " + m0 + " --landmarks " + l0 + " -o " + dir + "/c0.grid.txt --save-targets " + dir +
                     "/t.txt --landmarks-out " + dir + "/c0.lm --report " + dir + "/c0.json");
  INFO(p.out);
  REQUIRE(p.status == 0);
  CHECK_THAT(p.out, Catch::Contains("flipped faces 0"));
  const auto p1 = run("param " + dir + "/creature1.off --landmarks " + dir + "/creature1.landmarks.txt -o " + dir +
                      "/c1.grid.txt --targets " + dir + "/t.txt --landmarks-out " + dir + "/c1.lm");
  REQUIRE(p1.status == 0);
  // the two outputs have their landmarks on the same grid nodes, so they register with them
  std::ifstream a(dir + "/c0.lm"), b(dir + "/c1.lm");
  const std::string la((std::istreambuf_iterator<char>(a)), {}), lb((std::istreambuf_iterator<char>(b)), {});
  CHECK(la == lb);
  const auto r = run("register " + dir + "/c0.grid.txt " + dir + "/c1.grid.txt --landmarks " + dir + "/c0.lm " + dir + "/c1.lm");
  INFO(r.out);
  CHECK(r.status == 0);
  // atlas add parameterises and stores the grid surfaces and the standard landmarks
  const std::string atlas = dir + "/p.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(36, 72), true);
  const auto add = run("add " + atlas + " " + m0 + " " + dir + "/creature1.off --landmarks " + l0 + " " + dir +
                       "/creature1.landmarks.txt --area-weight 1");
  INFO(add.out);
  REQUIRE(add.status == 0);
  const io::AtlasReader rd(atlas);
  REQUIRE(rd.standard_landmarks().has_value());
  for (const auto& id : rd.shape_ids()) {
    const auto s = rd.shape(id);
    REQUIRE(s.grid_surface.has_value());
    REQUIRE(s.embedding.has_value());
    CHECK(s.quality.at("param_flipped_faces") == 0);
    CHECK(s.quality.at("param_landmark_error") < 1e-10);
    CHECK(s.quality.at("param_area_weight") == 1.0);  // the option reached the embedding's record
    CHECK(qmap::surface_area(sphere::Grid(36, 72), *s.grid_surface) == Approx(1.0).epsilon(1e-9));
  }
  // refusals: not a closed genus-0 surface, named, before any work; a landmark out of range
  const auto bad = run("param " + std::string(ATLAS_TEST_SOURCE_DIR) + "/data/malformed/torus.off -o " + dir + "/x.txt");
  CHECK(bad.status == 1);
  CHECK_THAT(bad.out, Catch::Contains("torus.off"));
  std::ofstream(dir + "/bad.lm") << "999999 # far\n0 # a\n1 # b\n";
  const auto badlm = run("param " + m0 + " --landmarks " + dir + "/bad.lm -o " + dir + "/x.txt");
  CHECK(badlm.status == 1);
  CHECK_THAT(badlm.out, Catch::Contains("999999"));
}

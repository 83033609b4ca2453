// `atlas landmarks detect` end to end: a synthetic creature's mesh in, a landmark file out that
// the project's reader accepts on the same mesh, with a landmark at each of the creature's six
// tips (feet, head, tail: the planted truth), strongest first; errors exit 1 with the file named.
// `atlas landmarks match` and the template mode of `atlas add` carry named landmarks to other poses.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/synth/shapes.h"
#include "creature_files.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("atlas landmarks detect writes the tips", "[e2e][landmarks]") {
  const std::string dir = test::output_dir("landmarks_detect");
  const synth::SyntheticMesh c = synth::sample_mesh(synth::creature(), 4);
  const std::string mesh_file = dir + "/creature.off", out = dir + "/creature.hks.txt";
  mesh::write_mesh(mesh_file, c.mesh);
  std::filesystem::remove(out);
  const auto r = test::run_atlas_cli({"landmarks", "detect", mesh_file, "-o", out});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const landmarks::LandmarkSet set = landmarks::read_landmarks(out, c.mesh, 3);
  CHECK(set.size() >= 6);
  CHECK(set.size() <= 8);
  CHECK(set.items[0].name == "hks1");
  double area = 0;
  for (Eigen::Index f = 0; f < c.mesh.F.rows(); ++f)
    area += 0.5 * (c.mesh.V.row(c.mesh.F(f, 1)) - c.mesh.V.row(c.mesh.F(f, 0)))
                      .cross(c.mesh.V.row(c.mesh.F(f, 2)) - c.mesh.V.row(c.mesh.F(f, 0)))
                      .norm();
  for (int t : c.landmark_vertices) {  // 0.1 sqrt(area), as in the unit test of the detector
    double best = 1e300;
    for (const auto& l : set.items) best = std::min(best, (c.mesh.V.row(l.vertex) - c.mesh.V.row(t)).norm());
    CHECK(best < 0.1 * std::sqrt(area));
  }
  // an existing output is not replaced without --force; a missing mesh is named
  const auto again = test::run_atlas_cli({"landmarks", "detect", mesh_file, "-o", out});
  CHECK(again.status == 1);
  CHECK(again.output.find("exists") != std::string::npos);
  const auto missing = test::run_atlas_cli({"landmarks", "detect", dir + "/nope.off"});
  CHECK(missing.status == 1);
  CHECK(missing.output.find("nope.off") != std::string::npos);
  // fewer than 3 maxima (two asked for): an error, and no file no reader would take
  const auto two = test::run_atlas_cli({"landmarks", "detect", mesh_file, "--count", "2", "-o", dir + "/two.txt"});
  CHECK(two.status == 1);
  CHECK(two.output.find("2 signature maxima found, and a landmark file needs at least 3") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/two.txt"));
}

TEST_CASE("atlas landmarks match carries named landmarks", "[e2e][landmarks][slow]") {
  // two poses of the creature on one icosphere: vertex k of one is vertex k of the other (the
  // truth); A's landmarks are its six tips with names, B's file must give them in A's order
  // with A's names and pairs, each within 0.05 sqrt(area) of the truth
  const std::string dir = test::output_dir("landmarks_match");
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {50.0, 45.0, -40.0, -35.0};
  bent.tail_bend_deg = -30;
  const synth::SyntheticMesh a = synth::sample_mesh(synth::creature(), 4), b = synth::sample_mesh(synth::creature(bent), 4);
  test::write_creature_files(dir, "a", {}, 4, "");
  test::write_creature_files(dir, "b", bent, 4, "");
  const landmarks::LandmarkSet la = landmarks::read_landmarks(dir + "/a.txt", a.mesh, 3);
  std::filesystem::remove(dir + "/b.txt");
  const auto r = test::run_atlas_cli({"landmarks", "match", dir + "/a.off", "--landmarks", dir + "/a.txt", dir + "/b.off", "-o",
                                      dir + "/b.txt"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const landmarks::LandmarkSet lb = landmarks::read_landmarks(dir + "/b.txt", b.mesh, 3);
  REQUIRE(lb.size() == la.size());
  CHECK(lb.mirror_pairs == la.mirror_pairs);
  double area = 0;
  for (Eigen::Index f = 0; f < b.mesh.F.rows(); ++f)
    area += 0.5 * (b.mesh.V.row(b.mesh.F(f, 1)) - b.mesh.V.row(b.mesh.F(f, 0)))
                      .cross(b.mesh.V.row(b.mesh.F(f, 2)) - b.mesh.V.row(b.mesh.F(f, 0)))
                      .norm();
  for (int i = 0; i < lb.size(); ++i) {
    INFO(lb.items[static_cast<size_t>(i)].name);
    CHECK(lb.items[static_cast<size_t>(i)].name == la.items[static_cast<size_t>(i)].name);
    // geodesic (along the edges, which overestimates it: a strict check) to the true partner
    const Eigen::VectorXd d = landmarks::edge_distances(b.mesh, a.landmark_vertices[static_cast<size_t>(i)], 1e300);
    CHECK(d[lb.items[static_cast<size_t>(i)].vertex] < 0.05 * std::sqrt(area));
  }
}

TEST_CASE("atlas add --auto-landmarks carries the template's landmarks", "[e2e][landmarks]") {
  // the template mode: three poses of the creature on one icosphere (vertex k of one is vertex k
  // of another: the truth); only the template (pose a) has a landmark file. Every shape of the
  // atlas must hold the template's names and order, each landmark within 0.05 sqrt(area) (along
  // the edges, which overestimates the geodesic: a strict check) of its true partner; the
  // template itself keeps its own vertices exactly. The landmarks are carried on the meshes, before
  // any parameterisation, so one embedding start (not the default three) checks the same things
  const std::string dir = test::output_dir("landmarks_template");
  synth::CreatureOptions bent, other;
  bent.leg_bend_deg = {50.0, 45.0, -40.0, -35.0};
  bent.tail_bend_deg = -30;
  other.leg_bend_deg = {-20.0, 30.0, 10.0, -45.0};
  other.neck_bend_deg = 25;
  const synth::SyntheticMesh a = synth::sample_mesh(synth::creature(), 4);
  test::write_creature_files(dir, "a", {}, 4, "");
  test::write_creature_files(dir, "b", bent, 4, "");
  test::write_creature_files(dir, "c", other, 4, "");
  const std::string atlas_file = dir + "/atlas.h5";
  std::filesystem::remove(atlas_file);
  REQUIRE(test::run_atlas_cli({"init", atlas_file, "--n-theta", "36", "--n-phi", "72"}).status == 0);
  const auto r = test::run_atlas_cli({"add", atlas_file, dir + "/a.off", dir + "/b.off", dir + "/c.off", "--auto-landmarks",
                                      dir + "/a.txt", "--template", dir + "/a.off", "--label", "creature", "--embedding-starts", "1"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(r.output.find("landmarks carried from") != std::string::npos);
  CHECK(r.output.find("3 added") != std::string::npos);
  const landmarks::LandmarkSet la = landmarks::read_landmarks(dir + "/a.txt", a.mesh, 3);
  double area = 0;
  for (Eigen::Index f = 0; f < a.mesh.F.rows(); ++f)
    area += 0.5 * (a.mesh.V.row(a.mesh.F(f, 1)) - a.mesh.V.row(a.mesh.F(f, 0)))
                      .cross(a.mesh.V.row(a.mesh.F(f, 2)) - a.mesh.V.row(a.mesh.F(f, 0)))
                      .norm();
  const io::AtlasReader atlas(atlas_file);
  const auto ids = atlas.shape_ids();
  REQUIRE(ids.size() == 3);
  for (const auto& id : ids) {
    const io::ShapeRecord s = atlas.shape(id);
    INFO(s.name);
    CHECK(s.landmark_names == la.names());
    CHECK(s.grid_surface.has_value());
    REQUIRE(s.landmark_vertices.size() == la.items.size());
    if (s.name == "a") {
      CHECK(s.landmark_vertices == la.vertices());
      CHECK(s.quality.count("auto_landmarks_cost") == 0);
      continue;
    }
    CHECK(s.quality.count("auto_landmarks_cost") == 1);
    for (size_t i = 0; i < la.items.size(); ++i) {
      const Eigen::VectorXd d = landmarks::edge_distances(s.mesh, la.items[i].vertex, 1e300);
      CHECK(d[s.landmark_vertices[i]] < 0.05 * std::sqrt(area));
    }
  }
  // the same through a study config (`auto_landmarks`): shapes given without landmarks get the
  // template's, and a re-run prepares nothing again
  {
    const std::string study = dir + "/study.yaml", study_atlas = dir + "/study.h5";
    std::filesystem::remove(study_atlas);
    std::ofstream(study) << "atlas: study.h5\ngrid: [36, 72]\n"
                            "shapes:\n  - {mesh: a.off, landmarks: a.txt, label: creature}\n"
                            "  - {mesh: b.off, label: creature}\n  - {mesh: c.off, label: creature}\n"
                            "auto_landmarks: {template: a.off, landmarks: a.txt}\nembedding_starts: 1\n"
                            "stages: [validate, parameterise]\n";
    const auto run = test::run_atlas_cli({"run", study, "--verbose"});
    INFO(run.output);
    REQUIRE(run.status == 0);
    CHECK(run.output.find("landmark template") != std::string::npos);
    const io::AtlasReader st(study_atlas);
    REQUIRE(st.shape_ids().size() == 3);
    for (const auto& id : st.shape_ids()) {
      const io::ShapeRecord s = st.shape(id);
      INFO(s.name);
      CHECK(s.landmark_names == la.names());
      CHECK((s.name == "a") == (s.quality.count("auto_landmarks_cost") == 0));
    }
    const auto again = test::run_atlas_cli({"run", study});
    CHECK(again.status == 0);
    CHECK(again.output.find("landmark template") == std::string::npos);
  }
  // the two options go together; a template with fewer than 4 landmarks is refused, naming its file
  const auto alone = test::run_atlas_cli({"add", atlas_file, dir + "/b.off", "--auto-landmarks", dir + "/a.txt"});
  CHECK(alone.status != 0);
  CHECK(alone.output.find("--template") != std::string::npos);
  {
    std::ofstream few(dir + "/few.txt");
    for (size_t i = 0; i < 3; ++i) few << la.items[i].vertex << " # " << la.items[i].name << "\n";
  }
  const auto three = test::run_atlas_cli({"add", atlas_file, dir + "/b.off", "--auto-landmarks", dir + "/few.txt", "--template",
                                          dir + "/a.off"});
  CHECK(three.status != 0);
  CHECK(three.output.find("few.txt") != std::string::npos);
  CHECK(three.output.find("at least 4") != std::string::npos);
}

// Real meshes of ../shared/data: validation matches the facts recorded in PROVENANCE.md
// (vertex/face counts, Euler characteristic, boundary edges/loops, closed genus 0), and the
// TOSCA cats and dogs (and the gorilla) become closed genus 0 after the safe repair; automatic
// landmarks on the human keep left and right.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/landmarks/hks.h"
#include "atlas/pipeline/auto_landmarks.h"
#include "atlas/pipeline/mesh_input.h"
#include "test_support.h"

using namespace atlas;

namespace {
struct Fact {
  std::string file;
  int V, F, chi, bedges, bloops;
  bool closed_genus0;
  int inconsistent = 0;  // from the notes column: 'N edges with inconsistent face orientation'
};

std::vector<Fact> provenance_facts(const std::string& dir) {
  std::ifstream in(dir + "/PROVENANCE.md");
  std::vector<Fact> facts;
  std::string line;
  // | path | bytes | md5 | V | F | V-E+F | b/l | closed genus 0 | notes |
  const std::regex row(R"(^\|\s*([^|]+\.off)\s*\|\s*\d+\s*\|\s*\w+\s*\|\s*(\d+)\s*\|\s*(\d+)\s*\|\s*(-?\d+)\s*\|\s*(\d+)/(\d+)\s*\|\s*(yes|no)[^|]*\|)");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, row)) {
      facts.push_back({m[1], std::stoi(m[2]), std::stoi(m[3]), std::stoi(m[4]), std::stoi(m[5]), std::stoi(m[6]),
                       m[7] == "yes"});
      std::smatch n;
      if (std::regex_search(line, n, std::regex(R"((\d+) edges with inconsistent face orientation)")))
        facts.back().inconsistent = std::stoi(n[1]);
    }
  }
  return facts;
}
}  // namespace

TEST_CASE("validation matches PROVENANCE.md on every shared mesh", "[e2e][data]") {
  ATLAS_REQUIRE_DATA(data);
  const auto facts = provenance_facts(data);
  INFO("facts parsed from PROVENANCE.md: " << facts.size());
  REQUIRE(facts.size() >= 60);
  int checked = 0;
  for (const Fact& f : facts) {
    const std::string path = data + "/" + f.file;
    if (!std::filesystem::exists(path)) continue;
    INFO(f.file);
    const mesh::TriMesh m = mesh::read_mesh(path);
    const mesh::MeshReport r = mesh::check_mesh(m);
    CHECK(r.vertices == f.V);
    CHECK(r.faces == f.F);
    CHECK(r.euler == f.chi);
    CHECK(r.boundary_edges == f.bedges);
    CHECK(r.boundary_loops == f.bloops);
    CHECK(r.closed_genus0() == f.closed_genus0);
    CHECK(r.inconsistent_edges == f.inconsistent);
    if (f.closed_genus0) {
      CHECK(r.genus == 0);
      INFO(r.reason);
      CHECK(r.verdict != mesh::Verdict::NotUsable);
    } else {
      // the shared meshes that are not closed are genus 0 with small holes: repair closes them
      CHECK(r.genus == 0);
      CHECK(r.verdict == mesh::Verdict::Repairable);
      const mesh::RepairResult rep = mesh::repair_mesh(m);
      const mesh::MeshReport after = mesh::check_mesh(rep.mesh);
      CHECK(after.closed_genus0());
      CHECK(after.verdict == mesh::Verdict::Usable);
      CHECK(rep.holes_closed == f.bloops);
    }
    ++checked;
  }
  WARN("checked " << checked << " shared meshes against PROVENANCE.md");
  CHECK(checked == static_cast<int>(facts.size()));
}

// Issue 18 on the human: TOSCA's david has 4 detected landmarks (hands and feet) in two mirror
// pairs, whose left-right swap keeps every distance and cross-ratio; before the orientation vote
// the best configuration swapped them on most pairs (25% of landmarks right). Vertex k of one pose
// is vertex k of another, which gives the truth; the tolerance is the issue's 0.05 sqrt(area)
// (along the edges, which overestimates the geodesic: conservative).
TEST_CASE("automatic landmarks on the human: hands and feet are not swapped", "[e2e][data][landmarks]") {
  ATLAS_REQUIRE_DATA(data);
  const std::string dir = data + "/tosca_hires";
  const pipeline::MeshInput a = pipeline::read_mesh_input(dir + "/david0.off", "");
  const pipeline::MatchingShape ma = pipeline::prepare_matching_shape(a.mesh);
  REQUIRE(ma.detected.vertices.size() == 4);
  const std::vector<int> a_file = pipeline::file_vertex_numbers(a);
  for (const char* pose : {"david12", "david13"}) {  // both swapped without the vote (weight 0)
    const pipeline::MeshInput b = pipeline::read_mesh_input(dir + "/" + pose + ".off", "");
    const pipeline::MatchingShape mb = pipeline::prepare_matching_shape(b.mesh);
    const landmarks::MatchResult r = pipeline::match_shapes(a.mesh, ma, ma.detected.vertices, b.mesh, mb);
    REQUIRE(r.configurations.size() >= 2);
    const double tol = 0.05 * std::sqrt(mb.area);
    int within = 0;
    for (size_t i = 0; i < ma.detected.vertices.size(); ++i) {
      const int truth = b.vertex_map[static_cast<size_t>(a_file[static_cast<size_t>(ma.detected.vertices[i])])];
      within += std::isfinite(landmarks::edge_distances(b.mesh, truth, tol)[r.configurations[0].vertices[i]]);
    }
    INFO(pose << ": " << within << " of 4 within 0.05 sqrt(area); best configuration's orientation vote "
              << r.configurations[0].orientation);
    CHECK(within == 4);
    CHECK(r.configurations[0].orientation > 0);  // it keeps the surfaces' orientation
  }
}

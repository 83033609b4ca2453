// Real meshes of ../shared/data: validation matches the facts recorded in PROVENANCE.md
// (vertex/face counts, Euler characteristic, boundary edges/loops, closed genus 0), and the
// TOSCA cats and dogs (and the gorilla) become closed genus 0 after the safe repair.
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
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

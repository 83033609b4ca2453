// Validation and repair: counts on known meshes, verdicts, and repairs that keep the shape.
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::mesh;

namespace {
TriMesh malformed(const std::string& name) { return read_mesh(test::source_dir() + "/data/malformed/" + name); }

// icosphere with the faces around one vertex removed: one hole of `valence` edges
TriMesh with_hole(int level, int vertex) {
  TriMesh m = synth::icosphere(level);
  std::vector<int> keep;
  for (int f = 0; f < m.F.rows(); ++f)
    if (m.F(f, 0) != vertex && m.F(f, 1) != vertex && m.F(f, 2) != vertex) keep.push_back(f);
  TriMesh out;
  out.V = m.V;
  out.F.resize(static_cast<int>(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) out.F.row(i) = m.F.row(keep[i]);
  return out;
}
}  // namespace

TEST_CASE("a clean sphere is usable and its counts are exact", "[mesh]") {
  const TriMesh m = synth::icosphere(3);
  const MeshReport r = check_mesh(m);
  CHECK(r.verdict == Verdict::Usable);
  CHECK(r.edges == 3 * m.F.rows() / 2);
  CHECK(r.euler == 2);
  CHECK(r.genus == 0);
  CHECK(r.components == 1);
  CHECK(r.boundary_edges == 0);
  CHECK(r.signed_volume > 0);
}

TEST_CASE("topological defects are counted", "[mesh]") {
  SECTION("torus: genus 1") {
    const MeshReport r = check_mesh(malformed("torus.off"));
    CHECK(r.genus == 1);
    CHECK(r.euler == 0);
    CHECK(r.verdict == Verdict::NotUsable);
    CHECK_THAT(r.reason, Catch::Contains("genus 1"));
  }
  SECTION("two components") {
    const MeshReport r = check_mesh(malformed("two_components.off"));
    CHECK(r.components == 2);
    CHECK(r.genus == 0);
    CHECK(r.verdict == Verdict::NotUsable);
  }
  SECTION("non-manifold edge and vertex") {
    CHECK(check_mesh(malformed("nonmanifold_edge.off")).nonmanifold_edges == 1);
    const MeshReport v = check_mesh(malformed("nonmanifold_vertex.off"));
    CHECK(v.nonmanifold_vertices == 1);
    CHECK(v.nonmanifold_edges == 0);
    CHECK(v.verdict == Verdict::NotUsable);
  }
  SECTION("open surface with a large boundary") {
    const MeshReport r = check_mesh(malformed("open_surface.off"));
    CHECK(r.boundary_edges == 120);
    CHECK(r.boundary_loops == 1);
    CHECK(r.verdict == Verdict::NotUsable);
  }
  SECTION("degenerate, non-finite, duplicate, inconsistent") {
    CHECK(check_mesh(malformed("degenerate_faces.off")).degenerate_faces == 1);
    CHECK(check_mesh(malformed("nan_coordinate.off")).nonfinite_vertices == 1);
    const MeshReport d = check_mesh(malformed("duplicate_vertices.off"));
    CHECK(d.duplicate_vertices == 1);
    CHECK(d.verdict == Verdict::Repairable);
    const MeshReport o = check_mesh(malformed("inconsistent_orientation.off"));
    CHECK(o.inconsistent_edges == 3);
    CHECK(o.orientable);
    CHECK(o.verdict == Verdict::Repairable);
  }
}

TEST_CASE("repair closes small holes, reorients and keeps the vertex map", "[mesh]") {
  TriMesh m = with_hole(3, 17);  // an interior vertex of valence 6 or 5
  const MeshReport before = check_mesh(m);
  CHECK(before.boundary_loops == 1);
  CHECK(before.unreferenced_vertices == 1);
  CHECK(before.verdict == Verdict::Repairable);
  // flip a few faces too
  for (int f = 0; f < 10; ++f) std::swap(m.F(f * 7, 1), m.F(f * 7, 2));
  const RepairResult rep = repair_mesh(m);
  const MeshReport after = check_mesh(rep.mesh);
  INFO(after.reason);
  CHECK(after.verdict == Verdict::Usable);
  CHECK(rep.holes_closed == 1);
  CHECK(rep.vertices_dropped == 1);
  CHECK(rep.vertex_map[17] == -1);
  // every kept vertex keeps its position under the map
  for (int v = 0; v < m.V.rows(); ++v)
    if (rep.vertex_map[v] >= 0) CHECK((rep.mesh.V.row(rep.vertex_map[v]) - m.V.row(v)).norm() == 0.0);
  // a hole larger than the limit is not closed
  RepairOptions small;
  small.max_hole_edges = 3;
  CHECK(check_mesh(repair_mesh(m, small).mesh).boundary_loops == 1);
}

TEST_CASE("an inward-oriented closed mesh is repaired by flipping", "[mesh]") {
  TriMesh m = synth::icosphere(2);
  for (int f = 0; f < m.F.rows(); ++f) std::swap(m.F(f, 1), m.F(f, 2));
  const MeshReport r = check_mesh(m);
  CHECK(r.signed_volume < 0);
  CHECK(r.verdict == Verdict::Repairable);
  CHECK(check_mesh(repair_mesh(m).mesh).verdict == Verdict::Usable);
}

TEST_CASE("coincident vertices of a closed surface are kept (merging would pinch it)", "[mesh]") {
  // two spheres' worth of structure is not needed: move one icosphere vertex onto another
  // non-adjacent one; the surface touches itself but stays a topological sphere
  TriMesh m = synth::icosphere(2);
  m.V.row(0) = -m.V.row(3);  // vertex 3 is antipodal-ish; make 0 and an unrelated vertex coincide
  m.V.row(0) = m.V.row(100);
  const MeshReport r = check_mesh(m);
  CHECK(r.duplicate_vertices == 1);
  CHECK(r.genus == 0);
  CHECK(repair_mesh(m).vertices_merged == 0);
}

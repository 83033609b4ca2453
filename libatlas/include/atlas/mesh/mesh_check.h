#pragma once
/// Topological and geometric validation of a triangle mesh, with a verdict on whether the
/// elastic-shape pipeline (closed genus-0 surfaces) can take it.
#include <string>
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

enum class Verdict {
  Usable,        ///< closed, connected, manifold, consistently and outward oriented, genus 0, clean
  Repairable,    ///< becomes Usable after the safe repairs of repair_mesh()
  NotUsable      ///< cannot be taken; `reason` says why
};

const char* to_string(Verdict v);

/// Options of check_mesh(); defaults in brackets.
struct CheckOptions {
  /// Boundary loops with at most this many edges count as small holes that repair may close [100].
  int max_hole_edges = 100;
  /// A face is degenerate when its area <= rel_degenerate_area * (bbox diagonal)^2 [1e-14],
  /// or when it repeats a vertex index.
  double rel_degenerate_area = 1e-14;
};

/// Everything check_mesh() measures. Counts refer to the mesh as given.
struct MeshReport {
  int vertices = 0, faces = 0;
  int referenced_vertices = 0;
  int edges = 0;                     ///< unique undirected edges
  int components = 0;                ///< connected components of the faces
  int boundary_edges = 0;            ///< edges used by exactly one face
  int boundary_loops = 0;
  std::vector<int> boundary_loop_sizes;  ///< edges per loop, sorted decreasing
  int nonmanifold_edges = 0;         ///< edges used by more than two faces
  int nonmanifold_vertices = 0;      ///< vertices whose faces form more than one fan
  int degenerate_faces = 0;
  /// vertices with exactly the coordinates of an earlier vertex; harmless on a closed manifold
  /// (the surface touches itself), a crack to merge when both copies lie on the boundary
  int duplicate_vertices = 0;
  int unreferenced_vertices = 0;
  int nonfinite_vertices = 0;        ///< vertices with a NaN or infinite coordinate
  int inconsistent_edges = 0;        ///< two-face edges traversed in the same direction by both
  bool orientable = true;            ///< false when no consistent orientation exists
  int euler = 0;                     ///< referenced vertices - edges + faces
  int genus = -1;                    ///< total genus; -1 when undefined (non-manifold, non-orientable)
  double signed_volume = 0.0;        ///< < 0 means faces point inward (closed meshes)
  int first_nonfinite_vertex = -1, first_degenerate_face = -1, first_nonmanifold_edge_face = -1;

  Verdict verdict = Verdict::NotUsable;
  std::string reason;                ///< one line: why not usable, or which repairs are needed
  std::vector<std::string> repairs;  ///< repairs needed (Repairable only)

  /// Topologically a sphere: one component, no boundary, manifold, orientable, genus 0
  /// (face orientation may still be inconsistent; the verdict checks that separately).
  bool closed_genus0() const;
};

/// Measure a mesh and give the verdict. Never throws for mesh content (NaN, out-of-range
/// indices are reported); @throws InvalidArgument only if F has an index outside [0, #V).
/// Cost: O(#F log #F).
MeshReport check_mesh(const TriMesh& mesh, const CheckOptions& opts = {});

/// One-line human summary of a report ("V=.. F=.. genus 0 ...").
std::string summary_line(const MeshReport& r);

}  // namespace atlas::mesh

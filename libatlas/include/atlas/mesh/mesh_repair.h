#pragma once
/// Safe repairs that turn a nearly-clean mesh into a closed, outward-oriented genus-0 mesh
/// without changing its shape: merge exact duplicate vertices, drop unreferenced vertices,
/// make face orientation consistent and outward, close small holes.
#include <string>
#include <vector>

#include "atlas/mesh/mesh_check.h"

namespace atlas::mesh {

struct RepairOptions {
  int max_hole_edges = 100;   ///< close boundary loops of at most this many edges [100]
  bool merge_duplicates = true;
  bool drop_unreferenced = true;
  bool fix_orientation = true;
  bool close_holes = true;
};

struct RepairResult {
  TriMesh mesh;                      ///< repaired mesh
  /// vertex_map[i] = index in `mesh` of input vertex i (duplicates map to the kept copy),
  /// -1 for a dropped unreferenced vertex. Hole-filling vertices are appended at the end.
  std::vector<int> vertex_map;
  std::vector<std::string> actions;  ///< what was done, one line each (empty: nothing needed)
  int holes_closed = 0, faces_flipped = 0, vertices_merged = 0, vertices_dropped = 0;
  int vertices_added = 0, faces_added = 0;
};

/// Apply the safe repairs. A hole is closed by a fan of triangles around one new vertex at the
/// centroid of the loop. Never fails: check the result with
/// check_mesh() to see whether it became usable. @throws InvalidArgument for bad indices.
/// Cost: O(#F log #F).
RepairResult repair_mesh(const TriMesh& mesh, const RepairOptions& opts = {});

}  // namespace atlas::mesh

#pragma once
/// A mesh file with its landmark file, read the way every command reads them: the mesh is
/// validated (mesh/mesh_check.h), a mesh that is usable after the safe repairs is repaired
/// (mesh/mesh_repair.h) with its landmark ids carried through the repair, and a mesh that is not
/// usable is refused with the reason. `atlas param`, `atlas add`, the benchmarks and the tests all
/// take their meshes through read_mesh_input.
#include <map>
#include <string>
#include <vector>

#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::pipeline {

struct MeshInputOptions {
  int max_hole_edges = 100;  ///< the safe repair closes boundary loops of at most this many edges
  int min_landmarks = 3;     ///< a landmark file must give at least this many
};

struct MeshInput {
  std::string path, landmark_path;
  mesh::TriMesh mesh;                 ///< closed, oriented genus 0 (repaired when it needed it)
  landmarks::LandmarkSet landmarks;   ///< vertex ids into `mesh`; empty without a landmark file
  /// input vertex i -> vertex of `mesh` (-1: dropped unreferenced vertex); identity when no repair
  std::vector<int> vertex_map;
  std::map<std::string, double> repair;  ///< repair_* counts (empty when no repair was needed)
  std::string repair_note;               ///< "" or what the repair did
  bool repaired() const { return !repair_note.empty(); }
};

/// @param landmark_path  "" for none
/// @throws IoError naming the file: unreadable or malformed, not usable even after the safe
///         repairs (with the reason: non-manifold, genus 2, ...), bad landmarks (index out of
///         range, duplicates, bad pairs, ...).
MeshInput read_mesh_input(const std::string& mesh_path, const std::string& landmark_path,
                          const MeshInputOptions& opts = {});

/// The inverse of `vertex_map`: for each vertex of `in.mesh`, its number in the file as given
/// (-1 for a vertex the repair added). Outputs that name vertices (landmark files) use these.
std::vector<int> file_vertex_numbers(const MeshInput& in);

}  // namespace atlas::pipeline

#include "atlas/pipeline/mesh_input.h"

#include "atlas/core/error.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"

namespace atlas::pipeline {

MeshInput read_mesh_input(const std::string& mesh_path, const std::string& landmark_path, const MeshInputOptions& o) {
  MeshInput out;
  out.path = mesh_path;
  out.landmark_path = landmark_path;
  mesh::TriMesh m = mesh::read_mesh(mesh_path);
  mesh::CheckOptions co;
  co.max_hole_edges = o.max_hole_edges;
  const mesh::MeshReport rep = mesh::check_mesh(m, co);
  if (rep.verdict == mesh::Verdict::NotUsable) throw IoError(mesh_path, "not usable: " + rep.reason);
  if (!landmark_path.empty()) out.landmarks = landmarks::read_landmarks(landmark_path, m, o.min_landmarks);
  out.vertex_map.resize(static_cast<size_t>(m.V.rows()));
  for (size_t v = 0; v < out.vertex_map.size(); ++v) out.vertex_map[v] = static_cast<int>(v);
  if (rep.verdict == mesh::Verdict::Repairable) {
    mesh::RepairOptions ro;
    ro.max_hole_edges = o.max_hole_edges;
    mesh::RepairResult r = mesh::repair_mesh(m, ro);
    for (auto& l : out.landmarks.items) {
      const int to = r.vertex_map[static_cast<size_t>(l.vertex)];
      if (to < 0)
        throw IoError(landmark_path, "landmark '" + l.name + "' is vertex " + std::to_string(l.vertex) +
                                         ", which no face uses (the repair drops it)");
      l.vertex = to;
      l.position = r.mesh.V.row(to).transpose();
    }
    // two landmarks on duplicate vertices that the repair merged are one vertex now
    for (size_t i = 0; i < out.landmarks.items.size(); ++i)
      for (size_t j = 0; j < i; ++j)
        if (out.landmarks.items[i].vertex == out.landmarks.items[j].vertex)
          throw IoError(landmark_path, "landmarks '" + out.landmarks.items[j].name + "' and '" + out.landmarks.items[i].name +
                                           "' are duplicate vertices of the mesh, which the repair merges into one (vertex " +
                                           std::to_string(out.landmarks.items[i].vertex) + " of the repaired mesh)");
    out.vertex_map = std::move(r.vertex_map);
    m = std::move(r.mesh);
    out.repair["repair_holes_closed"] = r.holes_closed;
    out.repair["repair_faces_flipped"] = r.faces_flipped;
    out.repair["repair_vertices_merged"] = r.vertices_merged;
    out.repair["repair_vertices_dropped"] = r.vertices_dropped;
    out.repair_note = rep.reason.substr(rep.reason.find(':') + 2);
  }
  out.mesh = std::move(m);
  return out;
}

std::vector<int> file_vertex_numbers(const MeshInput& in) {
  std::vector<int> to_file(static_cast<size_t>(in.mesh.V.rows()), -1);
  for (size_t i = 0; i < in.vertex_map.size(); ++i)
    if (in.vertex_map[i] >= 0) to_file[static_cast<size_t>(in.vertex_map[i])] = static_cast<int>(i);
  return to_file;
}

}  // namespace atlas::pipeline

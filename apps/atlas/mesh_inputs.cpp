#include "mesh_inputs.h"

#include <iomanip>
#include <iostream>

#include "atlas/core/error.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"

namespace atlas::app {

LoadedMesh load_mesh(const std::string& path, const std::string& landmark_file, int max_hole) {
  LoadedMesh out;
  mesh::TriMesh m = mesh::read_mesh(path);
  mesh::CheckOptions co;
  co.max_hole_edges = max_hole;
  const mesh::MeshReport rep = mesh::check_mesh(m, co);
  if (rep.verdict == mesh::Verdict::NotUsable) throw IoError(path, "not usable: " + rep.reason);
  if (!landmark_file.empty()) out.landmarks = landmarks::read_landmarks(landmark_file, m);
  if (rep.verdict == mesh::Verdict::Repairable) {
    mesh::RepairOptions ro;
    ro.max_hole_edges = max_hole;
    mesh::RepairResult r = mesh::repair_mesh(m, ro);
    for (auto& l : out.landmarks.items) l.vertex = r.vertex_map[l.vertex];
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

void print_param_report(const std::string& what, int vertices, const param::ParamResult& r) {
  const auto& d = r.distortion;
  const auto& f = r.fidelity;
  std::cout << std::fixed << what << ": " << vertices << " vertices, embedded in " << std::setprecision(2)
            << r.seconds_embed << " s (landmarks " << r.seconds_landmarks << " s, resampling " << r.seconds_resample
            << " s)\n"
            << "  flipped faces " << d.flipped << "; log(area ratio) mean |.| " << std::setprecision(3)
            << d.mean_abs_log << ", percentiles 5/50/95 " << d.p5 << " / " << d.p50 << " / " << d.p95 << "\n"
            << "  fidelity (% of diagonal): grid->mesh mean " << 100 * f.grid_to_mesh_mean << " p95 "
            << 100 * f.grid_to_mesh_p95 << "; mesh->grid mean " << 100 * f.mesh_to_grid_mean << " p95 "
            << 100 * f.mesh_to_grid_p95 << "\n";
  if (r.warp_steps > 0)
    std::cout << "  landmarks on their standard positions to " << std::scientific << std::setprecision(1)
              << r.landmark_error << " (chord; warp " << r.warp_steps << " steps)\n";
  std::cout << std::defaultfloat;
}

}  // namespace atlas::app

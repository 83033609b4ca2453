#include "atlas/mesh/mesh_repair.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <map>
#include <unordered_map>

#include "atlas/core/error.h"
#include "detail_topology.h"

namespace atlas::mesh {
RepairResult repair_mesh(const TriMesh& in, const RepairOptions& opts) {
  const int nv = static_cast<int>(in.V.rows());
  if (in.F.size() && (in.F.minCoeff() < 0 || in.F.maxCoeff() >= nv))
    throw InvalidArgument("repair_mesh: a face index is outside [0, #V)");
  RepairResult res;
  Faces F = in.F;

  // 1. Close cracks: merge boundary vertices with bit-identical coordinates onto the first such
  //    copy. Coincident vertices that are not both on the boundary are left alone: merging
  //    them would pinch a closed surface.
  std::vector<int> rep(nv);
  for (int v = 0; v < nv; ++v) rep[v] = v;
  if (opts.merge_duplicates) {
    std::vector<char> on_boundary(nv, 0);
    {
      const auto et = detail::build_edge_table(F, nv);
      for (int g = 0; g < et.num_edges(); ++g)
        if (et.group[g + 1] - et.group[g] == 1) {
          on_boundary[et.half[et.group[g]].from] = 1;
          on_boundary[et.half[et.group[g]].to] = 1;
        }
    }
    std::map<std::array<double, 3>, int> first;
    for (int v = 0; v < nv; ++v) {
      if (!in.V.row(v).allFinite() || !on_boundary[v]) continue;
      std::array<double, 3> p{in.V(v, 0) + 0.0, in.V(v, 1) + 0.0, in.V(v, 2) + 0.0};
      auto [it, inserted] = first.emplace(p, v);
      if (!inserted) {
        rep[v] = it->second;
        ++res.vertices_merged;
      }
    }
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) F(f, k) = rep[F(f, k)];
    if (res.vertices_merged) res.actions.push_back("merged " + detail::plural(res.vertices_merged, "duplicate boundary vertex") + " (closing cracks)");
  }

  // 2. Keep referenced vertices only (in their original order).
  std::vector<char> used(nv, 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[F(f, k)] = 1;
  std::vector<int> compact(nv, -1);
  int kept = 0;
  for (int v = 0; v < nv; ++v)
    if (used[v] || !opts.drop_unreferenced) compact[v] = kept++;
  Points V(kept, 3);
  for (int v = 0; v < nv; ++v)
    if (compact[v] >= 0) V.row(compact[v]) = in.V.row(v);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) F(f, k) = compact[F(f, k)];
  res.vertex_map.resize(nv);
  for (int v = 0; v < nv; ++v) res.vertex_map[v] = compact[rep[v]];
  // unreferenced = not used by a face and not merged into a used vertex
  for (int v = 0; v < nv; ++v)
    if (rep[v] == v && compact[v] < 0) ++res.vertices_dropped;
  if (res.vertices_dropped) res.actions.push_back("dropped " + detail::plural(res.vertices_dropped, "unreferenced vertex"));

  // 3. Consistent orientation.
  if (opts.fix_orientation) {
    const auto et = detail::build_edge_table(F, kept);
    std::vector<char> flip;
    if (detail::consistent_orientation(F, et, flip)) {
      // relative to the first face of each component; step 5 then makes the result outward
      for (Eigen::Index f = 0; f < F.rows(); ++f)
        if (flip[f]) {
          std::swap(F(f, 1), F(f, 2));
          ++res.faces_flipped;
        }
      if (res.faces_flipped) res.actions.push_back("reoriented " + detail::plural(res.faces_flipped, "face") + " consistently");
    }
  }

  // 4. Close small holes by a centroid fan.
  std::vector<std::array<int, 3>> new_faces;
  std::vector<Vec3> new_vertices;
  if (opts.close_holes) {
    const auto et = detail::build_edge_table(F, kept);
    const auto loops = detail::boundary_loops(et);
    for (const auto& loop : loops) {
      if (loop.size() < 3 || static_cast<int>(loop.size()) > opts.max_hole_edges) continue;
      // the loop follows the face direction of its edges; the cap must run the other way
      Vec3 c = Vec3::Zero();
      for (int v : loop) c += V.row(v).transpose();
      c /= static_cast<double>(loop.size());
      const int cv = kept + static_cast<int>(new_vertices.size());
      new_vertices.push_back(c);
      for (size_t i = 0; i < loop.size(); ++i) {
        const int a = loop[i], b = loop[(i + 1) % loop.size()];
        new_faces.push_back({b, a, cv});
      }
      ++res.holes_closed;
    }
    if (res.holes_closed) {
      res.vertices_added = static_cast<int>(new_vertices.size());
      res.faces_added = static_cast<int>(new_faces.size());
      res.actions.push_back("closed " + detail::plural(res.holes_closed, "hole") + " (" + detail::plural(res.faces_added, "face") +
                            " added)");
    }
  }
  Points V2(kept + static_cast<int>(new_vertices.size()), 3);
  V2.topRows(kept) = V;
  for (size_t i = 0; i < new_vertices.size(); ++i) V2.row(kept + static_cast<int>(i)) = new_vertices[i];
  Faces F2(F.rows() + static_cast<Eigen::Index>(new_faces.size()), 3);
  F2.topRows(F.rows()) = F;
  for (size_t i = 0; i < new_faces.size(); ++i)
    for (int k = 0; k < 3; ++k) F2(F.rows() + static_cast<Eigen::Index>(i), k) = new_faces[i][k];
  res.mesh.V = std::move(V2);
  res.mesh.F = std::move(F2);

  // 5. Outward orientation for a closed result.
  if (opts.fix_orientation && res.mesh.F.rows() > 0 && res.mesh.V.allFinite() && signed_volume(res.mesh) < 0) {
    for (Eigen::Index f = 0; f < res.mesh.F.rows(); ++f) std::swap(res.mesh.F(f, 1), res.mesh.F(f, 2));
    res.actions.push_back("flipped all faces to point outward");
  }
  return res;
}

}  // namespace atlas::mesh

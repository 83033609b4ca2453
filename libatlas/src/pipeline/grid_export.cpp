#include "atlas/pipeline/grid_export.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/mesh/mesh_io.h"

namespace atlas::pipeline {

mesh::VertexColors node_colours(const sphere::Grid& g) {
  const Points pts = sphere::grid_mesh_vertices(g, g.points());
  mesh::VertexColors c(pts.rows(), 3);
  for (int k = 0; k < pts.rows(); ++k) {
    const Vec3 s = pts.row(k).normalized();
    for (int d = 0; d < 3; ++d) c(k, d) = static_cast<std::uint8_t>(std::lround(127.5 * (1.0 + s[d])));
  }
  return c;
}

std::vector<std::string> registered_pair_files(const std::string& dir) {
  return {dir + "/fixed.ply", dir + "/moving_registered.ply"};
}

std::vector<std::string> path_files(const std::string& dir, int surfaces) {
  std::vector<std::string> out;
  for (int k = 0; k < surfaces; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "/path_%02d.ply", k);
    out.push_back(dir + name);
  }
  return out;
}

void write_registered_pair(const std::string& dir, const sphere::Grid& g, const Points& fixed, const Points& registered) {
  make_output_dir(dir);
  const auto files = registered_pair_files(dir);
  const mesh::VertexColors c = node_colours(g);
  mesh::TriMesh m{sphere::grid_mesh_vertices(g, fixed), sphere::grid_triangulation(g)};
  mesh::write_ply_colored(files[0], m, c);
  m.V = sphere::grid_mesh_vertices(g, registered);
  mesh::write_ply_colored(files[1], m, c);
}

void write_surfaces(const sphere::Grid& g, const std::vector<Points>& surfaces, const std::vector<std::string>& files) {
  ATLAS_REQUIRE(surfaces.size() == files.size(), "write_surfaces: one file name per surface");
  const mesh::VertexColors c = node_colours(g);
  const Faces F = sphere::grid_triangulation(g);
  for (size_t k = 0; k < surfaces.size(); ++k)
    mesh::write_ply_colored(files[k], {sphere::grid_mesh_vertices(g, surfaces[k]), F}, c);
}

void write_path(const std::string& dir, const sphere::Grid& g, const std::vector<Points>& path) {
  make_output_dir(dir);
  write_surfaces(g, path, path_files(dir, static_cast<int>(path.size())));
}

}  // namespace atlas::pipeline

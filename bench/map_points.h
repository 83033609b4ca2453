#pragma once
// Shared by the correspondence benchmarks: points on A's sphere carried through a registration's
// gamma (interpolated between grid nodes) onto B's sphere, and located in B's spherical mesh.
#include <vector>

#include "atlas/param/spherical_mesh.h"
#include "atlas/sphere/grid.h"
#include "atlas/sphere/grid_ops.h"

namespace bench {

struct MappedPoint {
  int face = -1;  ///< face of B (-1: not located)
  atlas::Vec3 bary = atlas::Vec3::Zero();
};

inline std::vector<MappedPoint> locate_all(const atlas::Points& ub, const atlas::param::SphericalMesh& b) {
  std::vector<MappedPoint> out(static_cast<size_t>(ub.rows()));
  for (Eigen::Index k = 0; k < ub.rows(); ++k) {
    const atlas::Vec3 s = ub.row(k).transpose().normalized();
    out[static_cast<size_t>(k)].face = b.locate(s, out[static_cast<size_t>(k)].bary);
  }
  return out;
}

inline std::vector<MappedPoint> map_through(const atlas::sphere::Grid& g, const atlas::Points& gamma,
                                            const atlas::Points& on_a, const atlas::param::SphericalMesh& b) {
  return locate_all(atlas::sphere::interpolate(g, gamma, on_a), b);
}

/// The inverse direction: gamma registers A onto B (B's node s_j <-> gamma(s_j) on A's sphere);
/// a point s of A's sphere goes to the t with gamma(t) = s, found by barycentric lookup in the
/// grid triangulation laid out by gamma (the poles by the mean of their nearest rings).
inline std::vector<MappedPoint> map_inverse(const atlas::sphere::Grid& g, const atlas::Points& gamma,
                                            const atlas::Points& on_a, const atlas::param::SphericalMesh& b) {
  atlas::Points img = atlas::sphere::grid_mesh_vertices(g, gamma);
  for (Eigen::Index k = 0; k < img.rows(); ++k) img.row(k).normalize();
  atlas::Points nodes = atlas::sphere::grid_mesh_vertices(g, g.points());
  for (Eigen::Index k = 0; k < nodes.rows(); ++k) nodes.row(k).normalize();
  const atlas::param::SphericalMesh inv(atlas::mesh::TriMesh{nodes, atlas::sphere::grid_triangulation(g)}, img);
  return locate_all(inv.evaluate(on_a), b);
}

}  // namespace bench

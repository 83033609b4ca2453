#pragma once
// Shared by the correspondence benchmarks: points on A's sphere carried through a registration's
// gamma (interpolated between grid nodes) onto B's sphere, and located in B's spherical mesh.
#include <vector>

#include "atlas/param/spherical_mesh.h"
#include "atlas/sphere/grid_ops.h"

namespace bench {

struct MappedPoint {
  int face = -1;  ///< face of B (-1: not located)
  atlas::Vec3 bary = atlas::Vec3::Zero();
};

inline std::vector<MappedPoint> map_through(const atlas::sphere::Grid& g, const atlas::Points& gamma,
                                            const atlas::Points& on_a, const atlas::param::SphericalMesh& b) {
  atlas::Points ub = atlas::sphere::interpolate(g, gamma, on_a);
  std::vector<MappedPoint> out(static_cast<size_t>(ub.rows()));
  for (Eigen::Index k = 0; k < ub.rows(); ++k) {
    const atlas::Vec3 s = ub.row(k).transpose().normalized();
    out[static_cast<size_t>(k)].face = b.locate(s, out[static_cast<size_t>(k)].bary);
  }
  return out;
}

}  // namespace bench

#pragma once
/// Quality figures of a spherical parameterisation: flipped triangles and the distribution of
/// per-face area distortion log(a_f / A_f), where a_f is the spherical triangle's area and A_f the
/// surface triangle's, each divided by its total (so a perfect equiareal map gives 0 everywhere).
/// Cost O(#F log #F).
#include "atlas/mesh/tri_mesh.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/sphere/grid.h"

namespace atlas::param {

struct DistortionStats {
  int faces = 0;
  int flipped = 0;            ///< faces with det[u_a, u_b, u_c] <= 0
  double mean_abs_log = 0;    ///< surface-area-weighted mean of |log(a_f / A_f)|
  double p5 = 0, p50 = 0, p95 = 0;  ///< percentiles of log(a_f / A_f) over faces (by count)
  double min_log = 0, max_log = 0;
};

/// @param sphere #V x 3 unit vectors. Faces with a zero surface area are left out.
/// @throws InvalidArgument on size mismatch.
DistortionStats area_distortion(const mesh::TriMesh& mesh, const Points& sphere);

/// Resampling fidelity: how well the grid surface (the mesh sampled at the grid nodes, closed by
/// its values at the two poles and triangulated as sphere::grid_triangulation) reproduces the
/// mesh. Distances are divided by the mesh's bounding-box diagonal.
struct FidelityStats {
  double grid_to_mesh_mean = 0, grid_to_mesh_p95 = 0;  ///< grid nodes -> nearest point of the mesh
  double mesh_to_grid_mean = 0, mesh_to_grid_p95 = 0;  ///< mesh vertices and face centroids -> grid surface
  double mean = 0, p95 = 0;  ///< two-sided: the larger of the two directions
};

/// Cost O((#N + #V + #F) log(#N + #F)).
FidelityStats resampling_fidelity(const SphericalMesh& sm, const sphere::Grid& grid);
/// The same with the grid samples already computed (sm.resample(grid), #N x 3).
FidelityStats resampling_fidelity(const SphericalMesh& sm, const sphere::Grid& grid, const Points& samples);

/// Area of the spherical triangle (a, b, c) of unit vectors, signed by orientation
/// (Van Oosterom & Strackee). Exact to round-off.
double spherical_triangle_area(const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace atlas::param

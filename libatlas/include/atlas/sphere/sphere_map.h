#pragma once
/// Maps gamma: S^2 -> S^2 tabulated on a sphere::Grid (#N x 3 unit vectors, G(s_k) = gamma(s_k)):
/// the re-parameterisations of registration and the landmark warp. Composition with the
/// exponential map of a tangent field, transfer between grids, and the fold check.
/// Every function is O(#N) and deterministic whatever the thread count.
#include "atlas/sphere/grid.h"

namespace atlas::sphere {

/// G o exp(eps v): the map s -> G(exp_s(eps v(s))), with G interpolated bilinearly
/// (sphere/grid_ops.h) and renormalised. v (#N x 3) is a tangent field, eps its step. #N x 3.
/// @throws InvalidArgument on size mismatch.
Points compose_exp(const Grid& grid, const Points& G, const Points& v, double eps);

/// G carried from grid `from` to grid `to` through its displacement field d(s) = log_s(G(s)):
/// d is interpolated piecewise-linearly over the triangles of grid_triangulation(from) (pole fans
/// included, in (theta, phi)), and G'(s) = exp_s(d(s) projected on T_s S^2). Exact for the
/// identity and for maps whose displacement is linear on the triangles. If that would fold the
/// map, G itself is interpolated piecewise-linearly instead, which keeps it orientation-preserving
/// on every triangle where min_jacobian() certified it. Returns G when the grids are equal.
/// @throws InvalidArgument when G does not match `from`.
Points resample_map(const Grid& from, const Points& G, const Grid& to);

/// Smallest ratio (mapped signed area) / (original area) over the triangles of the grid mesh
/// (grid_triangulation) under the map G (#N x 3 unit vectors; the poles map to the normalised
/// mean of their nearest ring). <= 0 means a fold. @throws InvalidArgument on size mismatch.
double min_jacobian(const Grid& grid, const Points& G);

}  // namespace atlas::sphere

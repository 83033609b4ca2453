#pragma once
// Internal to the sphere module: the spherical angles of many unit vectors at once, for the
// bilinear lookup of grid_ops.cpp (sphere::interpolate), where std::atan2 (two calls a query,
// ~18 ns each) was the largest single item of a shape distance's profile.

namespace atlas::sphere::detail {

/// The grid coordinates of the rows of q (a row-major n x 3 array of unit vectors): t[p] =
/// theta / dtheta - 0.5 and u[p] = phi / dphi, theta in [0, pi] and phi in [0, 2 pi) as
/// to_spherical gives them (rings at theta = (i + 1/2) dtheta, columns at phi = j dphi). Each
/// angle is within 2 ulp of std::atan2's (measured on 2e7 arguments; see angles.cpp), the same on
/// every CPU and thread count. ~6 ns a vector with AVX2, ~15 ns without (two std::atan2: 36 ns).
void grid_coordinates(const double* q, int n, double dtheta, double dphi, double* t, double* u);

}  // namespace atlas::sphere::detail

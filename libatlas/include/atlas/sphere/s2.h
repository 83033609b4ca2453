#pragma once
/// Geometry of the unit sphere S^2: spherical coordinates, exponential and logarithm maps,
/// geodesic distance, tangent frames. Angles in radians; points are unit 3-vectors.
#include "atlas/core/types.h"

namespace atlas::sphere {

/// Unit vector of colatitude theta in [0, pi] and azimuth phi.
Vec3 from_spherical(double theta, double phi);
/// (theta in [0, pi], phi in [0, 2 pi)) of a non-zero vector.
void to_spherical(const Vec3& p, double& theta, double& phi);

/// Geodesic distance (angle) between unit vectors, accurate for near and antipodal points.
double angle_between(const Vec3& p, const Vec3& q);

/// exp_p(v) = cos|v| p + sin|v| v/|v| for v tangent at p; exactly p when |v| < 1e-300.
Vec3 exp_map(const Vec3& p, const Vec3& v);
/// log_p(q): the tangent vector at p of length angle(p, q) pointing along the geodesic to q.
/// Zero for q = p; for q = -p an arbitrary direction of length pi.
Vec3 log_map(const Vec3& p, const Vec3& q);

/// An orthonormal tangent frame (t1, t2) at p with t1 x t2 = p, well-defined everywhere
/// (not the e_theta/e_phi frame, which is singular at the poles).
void tangent_frame(const Vec3& p, Vec3& t1, Vec3& t2);

/// Normalise every row of a #N x 3 array to unit length.
Points normalised_rows(const Points& p);

}  // namespace atlas::sphere

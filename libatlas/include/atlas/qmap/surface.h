#pragma once
/// Surfaces f: S^2 -> R^3 sampled on a sphere::Grid (#N x 3) and their q-maps.
///
/// With f_theta, f_phi the central-difference derivatives (sphere/grid_ops.h):
///   a(s)   = f_theta x f_phi / sin(theta)      area normal (unnormalised; length units^2)
///   |a|(s) = area multiplication factor relative to the sphere's ds
///   A(f)   = integral of |a| ds                surface area (length units^2)
///   c(f)   = integral of f |a| ds / A          area-weighted centroid
///   q(s)   = sqrt(|a|(s)) f(s)                 the q-map (Kurtek et al. 2013, eq. 1)
/// All integrals use the grid quadrature. Errors O(h^2) for smooth f.
#include "atlas/sphere/grid.h"

namespace atlas::qmap {

/// Area normal a = f_theta x f_phi / sin(theta), #N x 3.
Points area_normal(const sphere::Grid& g, const Points& f);
/// Area factor |a|, #N.
Eigen::VectorXd area_factor(const sphere::Grid& g, const Points& f);
/// Surface area A(f).
double surface_area(const sphere::Grid& g, const Points& f);
/// Area-weighted centroid c(f).
Vec3 centroid(const sphere::Grid& g, const Points& f);
/// The same from f's area factor af = area_factor(g, f) (#N) when the caller has it already.
Vec3 centroid(const sphere::Grid& g, const Points& f, const Eigen::VectorXd& af);

/// Translation and scale removed by normalise(): f_normalised = (f - centroid) / scale,
/// scale = sqrt(A(f)) so the result has unit area.
struct Normalisation {
  Vec3 centroid = Vec3::Zero();
  double scale = 1.0;
  /// (p - centroid) / scale for every row of p (#P x 3): points of the same surface in its
  /// normalised frame (e.g. the vertices of the mesh the grid surface was sampled from).
  Points apply(const Points& p) const;
};

/// Centre at the area-weighted centroid and scale to unit area: (f - c) / sqrt(A). A surface far
/// from the origin for its size (|c| > 1e4 sqrt(A)) is centred once more, since the centroid of
/// large coordinates leaves a residue of order u |c| / sqrt(A); so the result has centroid 0 to
/// round-off relative to its size, and area 1 to round-off, wherever the surface was.
/// @param[out] info  if non-null, the centroid and scale that were removed.
/// @throws NumericalError when f is non-finite or has zero area.
Points normalise(const sphere::Grid& g, const Points& f, Normalisation* info = nullptr);

/// q-map q = sqrt(|a|) f, #N x 3.
Points q_map(const sphere::Grid& g, const Points& f);

}  // namespace atlas::qmap

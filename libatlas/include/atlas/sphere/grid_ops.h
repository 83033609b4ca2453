#pragma once
/// Calculus on a sphere::Grid: central differences with across-pole ghost rows, quadrature,
/// L2 inner products and interpolation of grid functions at arbitrary points of S^2.
///
/// Fields are stored one row per node (node k = i * n_phi + j): scalar fields as #N vectors,
/// R^3-valued fields (surfaces f, q-maps, Cartesian tangent fields) as #N x 3 arrays.
/// Ghost rows: the row "above" ring 0 is ring 0 at column j + n_phi/2 (the point across the
/// north pole), likewise below the last ring; Cartesian values need no sign change there.
#include <functional>

#include "atlas/sphere/grid.h"

namespace atlas::sphere {

/// d/dtheta by second-order central differences (error O(dtheta^2)). #N x 3 -> #N x 3.
Points diff_theta(const Grid& g, const Points& f);
/// d/dphi by second-order central differences, periodic (error O(dphi^2)).
Points diff_phi(const Grid& g, const Points& f);
Eigen::VectorXd diff_theta(const Grid& g, const Eigen::VectorXd& u);
Eigen::VectorXd diff_phi(const Grid& g, const Eigen::VectorXd& u);

/// Surface divergence of a Cartesian tangent field b (#N x 3) by central differences:
/// div b = e_theta . d_theta b + e_phi . d_phi b / sin(theta). Error O(h^2).
Eigen::VectorXd divergence_fd(const Grid& g, const Points& b);

/// Quadrature sum_k w_k u_k ~ integral of u over S^2 (ds, total area 4 pi).
double integrate(const Grid& g, const Eigen::VectorXd& u);
/// L2 inner product sum_k w_k u_k . v_k of two #N x 3 fields.
double inner(const Grid& g, const Points& u, const Points& v);
/// L2 norm sqrt(inner(u, u)).
double norm(const Grid& g, const Points& u);

/// Bilinear interpolation in (theta, phi) of a grid field at unit points (#P x 3), periodic
/// in phi and continued across the poles by the ghost rows. Exact for constants; error O(h^2).
/// Cost O(#P). @pre queries are non-zero (they are normalised internally).
Points interpolate(const Grid& g, const Points& f, const Points& queries);
Eigen::VectorXd interpolate(const Grid& g, const Eigen::VectorXd& u, const Points& queries);

/// Values at the nodes of `coarse` of a field on `fine`, when the coarse nodes are fine nodes
/// (sphere::coarse_grid with an odd factor): a plain subsampling, no interpolation.
/// @throws InvalidArgument if the grids do not nest that way.
Points restrict_nested(const Grid& fine, const Grid& coarse, const Points& f);

/// Values at the nodes of `to` of a field on `from`, for any two grids: restrict_nested (plain
/// subsampling, exact) when the nodes of `to` are nodes of `from` (nests()), else bilinear
/// interpolation at them (interpolate(), error O(h^2) of `from`). Both are point samplings: neither
/// filters detail above the coarse grid's resolution.
Points transfer(const Grid& from, const Grid& to, const Points& f);

/// Evaluate a function of the unit vector at every node (#N x 3).
Points sample(const Grid& g, const std::function<Vec3(const Vec3&)>& fn);

}  // namespace atlas::sphere

#pragma once
// Internal to the registration (register_surfaces.cpp): the descent along the cell-ratio floor.
//
// A registration step is taken only if the map's smallest cell area ratio stays above a floor
// (RegistrationOptions::min_jacobian). A map whose best descent direction compresses a cell that
// is already at the floor is blocked there although E can still decrease along directions that
// leave that cell alone. These functions give the first-order model of the cells near the floor
// and the nearest direction that does not shrink them (to first order), so the descent can slide
// along the floor instead of stopping at it (docs/registration.md, "Sliding along the floor").
#include <functional>
#include <vector>

#include "atlas/core/types.h"
#include "atlas/sphere/grid.h"

namespace atlas::registration::detail {

/// A triangle of min_jacobian's mesh (sphere::grid_triangulation with the pole fans): its nodes
/// (node[0] = -1 for the north pole, -2 for the south pole: a fan cell), its area ratio under G
/// and the ratio's derivative with respect to each node's image. A pole's image is the normalised
/// sum S of its ring's images, so for a fan cell the ratio also moves with every node of that
/// ring: by d_pole . dG_j, d_pole = (I - P P^T) d_ratio[0] / |S|, P = S / |S|.
struct FloorCell {
  int node[3] = {-1, -1, -1};
  Vec3 d_ratio[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  Vec3 d_pole = Vec3::Zero();  ///< fan cells only (see above)
  double ratio = 0;
};

/// The triangles whose ratio under G (#N x 3) is below `band`, the smallest first (ties in the
/// order of min_jacobian's loop), at most max_cells of them. Their ratios are the numbers
/// sphere::min_jacobian takes the minimum of, bit for bit. O(#N).
/// @throws InvalidArgument when G does not match the grid.
std::vector<FloorCell> cells_below(const sphere::Grid& g, const Points& G, double band, int max_cells);

/// The gradient of each cell's ratio with respect to the coefficients x of a step v = sum_i x_i b_i
/// (the tangent fields of basis/tangent_basis.h up to `degree`, full numbering), at x = 0:
///   dr/dx_i = sum_k (dr/dG_k . J_k b_i(s_k))   (k: the cell's nodes, and a fan cell's whole ring),
/// J_k the derivative of the step's image at node k along the tangent plane, by central differences
/// of `image` (the trial map's values at arbitrary points of the level's grid: #P x 3 in, #P x 3
/// out) with steps a quarter of the grid spacing; nodes in `pinned` (landmarks) do not move. The
/// image is a bilinear look-up, whose slopes jump across the grid lines through a node: the
/// central differences give the mean of the two one-sided slopes along each axis, so for a step
/// in one direction the model is right to O(h) (h the spacing), for the symmetric difference to
/// O(h^2). Returns one vector of size tangent_basis_size(degree) per cell. Cost O(#cells L^2 +
/// n_phi L^2) (a fan cell's ring). @throws InvalidArgument when `image` returns the wrong size.
std::vector<Eigen::VectorXd> ratio_gradients(const sphere::Grid& g, int degree, const std::vector<FloorCell>& cells,
                                             const std::function<Points(const Points&)>& image,
                                             const std::vector<int>& pinned);

/// The vector d nearest p (Euclidean) with c . d >= 0 for every c in C: Hildreth's dual
/// coordinate ascent, d = p + sum_c lambda_c c with lambda >= 0, in a fixed order (deterministic).
/// Exact when the constraints are orthogonal; otherwise within 1e-12 |p| of the constraints after
/// at most 500 sweeps. Zero vectors in C are ignored. @throws InvalidArgument on a size mismatch.
Eigen::VectorXd nearest_in_cone(const Eigen::VectorXd& p, const std::vector<Eigen::VectorXd>& C);

}  // namespace atlas::registration::detail

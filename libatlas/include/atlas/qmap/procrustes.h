#pragma once
/// Optimal rotation (Procrustes, rotations only) between two fields or point sets.
#include "atlas/sphere/grid.h"

namespace atlas::qmap {

/// The rotation O in SO(3) maximising sum_k w_k x_k . (O y_k), i.e. minimising
/// sum_k w_k |x_k - O y_k|^2: with A = sum_k w_k x_k y_k^T = U S V^T, O = U diag(1,1,det(U V^T)) V^T.
/// Never a reflection. @param x, y  #P x 3; @param w  #P non-negative weights (empty: all 1).
/// @throws InvalidArgument on size mismatch.
Rotation optimal_rotation(const Points& x, const Points& y, const Eigen::VectorXd& w = Eigen::VectorXd());

/// The rotation O maximising <q1, O q2> in L2(S^2) (grid quadrature). For q-maps this is the
/// optimal rotation of f2 onto f1 (rotating f rotates q). Cost O(#N).
Rotation optimal_rotation(const sphere::Grid& g, const Points& q1, const Points& q2);

/// Apply a rotation to every row: y_k = O x_k.
Points rotate(const Rotation& O, const Points& x);

}  // namespace atlas::qmap

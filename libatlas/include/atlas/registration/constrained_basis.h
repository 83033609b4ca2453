#pragma once
/// Tangent fields that vanish at the landmarks (Kurtek et al. 2013, sec. 3.2), as the null space
/// of the landmark evaluation matrix: C (2n x M), C[(k,a), i] = t_ka . b_i(s_k) with an
/// orthonormal tangent frame (t_k1, t_k2) at each landmark s_k and b_i the fields of degree <= L.
/// With C = U S V^T, the null space N = V(:, r+1..M) has orthonormal columns, so the fields
/// b^_j = sum_i N_ij b_i are L2-orthonormal and span exactly the constrained fields.
#include "atlas/core/types.h"

namespace atlas::registration {

struct ConstrainedBasis {
  int max_degree = 0;
  Eigen::MatrixXd null_space;  ///< M x (M - 2n)
  Eigen::MatrixXd projector;   ///< M x M, N N^T: coefficients -> constrained coefficients
  double conditioning = 1;     ///< sigma_min / sigma_max of C (small = landmarks nearly coincide)
};

/// @param landmarks n x 3 unit vectors (may be empty: then N = I, the unconstrained group).
/// @throws NumericalError when C is rank deficient (landmarks too close for degree L, or
/// 2n >= M: too many landmarks for the degree).
ConstrainedBasis constrained_basis(int max_degree, const Points& landmarks);

}  // namespace atlas::registration

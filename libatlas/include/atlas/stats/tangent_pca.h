#pragma once
/// Principal component analysis in the tangent space at a mean mu under the pull-back metric
/// <<., .>>_mu (shape_space/tangent_space.h), of tangent vectors v_1..v_n (the shooting vectors of
/// the shapes at their Karcher mean, stats/karcher_mean.h):
///
///   K = 1/(n-1) sum_i v_i (x) v_i   (not centred: at a Karcher mean sum_i v_i = 0 to the
///                                    descent's tolerance; n = 1 uses 1 instead of n-1)
///
/// computed through the n x n Gram matrix G_ij = <<v_i, v_j>>_mu: if G a_k = (n-1) lambda_k a_k
/// (|a_k| = 1), the modes e_k = sum_i a_ik v_i / sqrt((n-1) lambda_k) are metric-orthonormal,
/// lambda_k are K's eigenvalues (variances, decreasing, >= 0), and the scores s_ik = <<v_i, e_k>>
/// = sqrt((n-1) lambda_k) a_ik reconstruct every v_i = sum_k s_ik e_k when all modes are kept.
/// Cost: n push-forwards and n^2 inner products (O(n^2 N)), a dense eigensolve (O(n^3); for n > 400
/// and k < n / 2, Spectra's Lanczos solver for the top k), k combinations (O(k n N)).
#include <cstdint>
#include <vector>

#include "atlas/shape_space/pre_shape.h"

namespace atlas::stats {

struct TangentPca {
  Eigen::VectorXd variance;        ///< k variances lambda_k, decreasing
  std::vector<Points> modes;       ///< k metric-orthonormal modes e_k (#N x 3 each)
  Eigen::MatrixXd scores;          ///< n x k: s_ik = <<v_i, e_k>>_mu
  double total_variance = 0;       ///< trace of K (sum over all modes, including those not kept)
  Eigen::VectorXd explained() const { return total_variance > 0 ? Eigen::VectorXd(variance / total_variance) : variance; }
};

/// @param modes  how many to keep (<= 0: every mode with lambda > 1e-12 x the largest)
/// @throws InvalidArgument (no vectors, sizes), NumericalError (non-finite values).
TangentPca tangent_pca(const shape_space::PreShape& mu, const std::vector<Points>& v, int modes = 0);

/// sum_k c_k e_k for coefficients c (size <= number of modes).
Points combine_modes(const TangentPca& pca, const Eigen::VectorXd& c);

/// n tangent vectors drawn from the Gaussian model: sum_k z_k sqrt(lambda_k) e_k, z ~ N(0, I),
/// from a seeded std::mt19937_64 (the same seed gives the same vectors on every machine: the
/// normal deviates are made by Box-Muller from the generator's raw bits).
std::vector<Points> sample_tangent(const TangentPca& pca, int n, std::uint64_t seed);

}  // namespace atlas::stats

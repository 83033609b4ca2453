#pragma once
/// The tangent space of the pre-shape space at a pre-shape mu, under the pull-back of the L2
/// metric on q-maps (Kurtek et al. 2013, sec. 2.3):
///   <<v, w>>_mu = < dQ_mu[v], dQ_mu[w] >   (grid quadrature, qmap/q_derivative.h),
/// for tangent vectors v, w: #N x 3 fields on mu's grid (a velocity of the surface at every node).
/// Shooting vectors of geodesics (log_map), principal directions and Karcher-mean steps are such
/// fields. The pre-shape space is {f : centroid(f) = 0, area(f) = 1}; its tangent space at mu is
/// {v : dc_mu[v] = 0, dA_mu[v] = 0} (four linear conditions). Cost: O(N) per inner product.
#include <vector>

#include "atlas/shape_space/pre_shape.h"

namespace atlas::shape_space {

/// dQ_mu[v]: the image of v in the q-space (#N x 3). The metric is the L2 product of these.
Points push_forward(const PreShape& mu, const Points& v);
/// <<v, w>>_mu. @throws InvalidArgument on size mismatch.
double inner(const PreShape& mu, const Points& v, const Points& w);
/// sqrt(<<v, v>>_mu).
double norm(const PreShape& mu, const Points& v);
/// Gram matrix G_ij = <<v_i, v_j>>_mu (n x n), each v_i pushed forward once: O(n N + n^2 N).
Eigen::MatrixXd gram(const PreShape& mu, const std::vector<Points>& v);

/// The derivatives of the pre-shape constraints along v: (dc_x, dc_y, dc_z, dA)[v], exact for the
/// discrete centroid and area (qmap/surface.h) to first order.
Eigen::Vector4d constraint_derivative(const PreShape& mu, const Points& v);

/// The projection of v onto T_mu = {v : dc_mu[v] = 0, dA_mu[v] = 0}, orthogonal in the metric
/// <<., .>>_mu: v minus a combination of the four metric gradients N_i = G^-1 g_i of the
/// constraints (g_i their L2 gradients, G = dQ_mu^* dQ_mu), chosen so that the result satisfies
/// the constraints exactly. The N_i are solved for in the span of the harmonic fields of degree
/// <= 8 (each coordinate, translations included) and mu itself (the scaling), by Galerkin: the
/// full-grid system is ill-conditioned (G ranges from min |a| to ~1/h^2). So the result is
/// metric-orthogonal to that span's part of the normal space, exactly tangent, and idempotent.
/// The N_i are computed on the first call for a mu (about 0.4 s on the default grid) and kept with
/// it; later calls cost O(N). @throws NumericalError at a degenerate surface.
Points project_tangent(const PreShape& mu, const Points& v);

}  // namespace atlas::shape_space

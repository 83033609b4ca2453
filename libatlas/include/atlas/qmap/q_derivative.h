#pragma once
/// The differential of the discrete q-map Q(f) = sqrt(|a|) f (qmap/surface.h) and its exact
/// adjoint in the grid inner product <x, y> = sum_k w_k x_k . y_k:
///   dQ_f[df] = sqrt(|a|) df + f (n . da) / (2 sqrt(|a|)),  da = (df_theta x f_phi + f_theta x df_phi) / sin(theta),
/// with n = a / |a| and the same central differences (ghost rows) as Q itself, so that
/// <u, dQ_f[df]> = <dQ_f^*[u], df> holds to round-off. |a| is clamped below at 1e-12 in the
/// divisions (never in Q). Cost O(N) each.
#include "atlas/sphere/grid.h"

namespace atlas::qmap {

/// dQ_f[df], #N x 3.
Points dq(const sphere::Grid& g, const Points& f, const Points& df);
/// dQ_f^*[u], #N x 3 (adjoint in the weighted grid inner product).
Points dq_adjoint(const sphere::Grid& g, const Points& f, const Points& u);

}  // namespace atlas::qmap

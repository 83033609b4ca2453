#pragma once
// Internal to the qmap module: the area factor |f_theta x f_phi| / sin(theta) of the inner nodes
// of one ring (qmap::area_factor), compiled on its own with a vectorised clone for AVX2 (no FMA)
// and flags that change no result. Each node's number is the same sequence of roundings as the
// per-node Eigen expression ((f_dn - f_up) s_t) x ((f_next - f_prev) s_p) / sin, then its norm
// (Eigen's vectorised order, (x^2 + y^2) + z^2), on any CPU (-ffp-contract=off: no product is
// fused, whatever the -march; ring_sums.h).

namespace atlas::qmap::detail {

/// af[j] for j = 0 .. n - 1 of a ring whose nodes (row-major x, y, z) start at mid, with the rings
/// above and below at up and dn (the same columns); mid[-3 .. -1] and mid[3 n .. 3 n + 2] are
/// the phi neighbours of the first and last node (the caller passes the nodes 1 .. n_phi - 2).
void ring_area_factor(int n, const double* up, const double* mid, const double* dn, double st, double sp,
                      double inv_s, double* af);

/// For nodes k = 0 .. n - 1 of one ring (row-major x, y, z arrays): a = (ft x fp) / sin (inv_s =
/// 1 / sin theta), area = |a|, clamped = max(area, min_area), sqrt_area = sqrt(clamped), as
/// QDerivative's constructor computes them node by node.
void ring_area_normals(int n, const double* ft, const double* fp, double inv_s, double min_area, double* a,
                       double* area, double* clamped, double* sqrt_area);

/// For nodes k = 0 .. n - 1 (row-major x, y, z arrays): A = w_k (fp x beta), B = w_k (beta x ft),
/// the first part of QDerivative::through_da.
void cross_weighted(int n, const double* w, const double* fp, const double* ft, const double* beta, double* A,
                    double* B);

}  // namespace atlas::qmap::detail

#pragma once
/// Real orthonormal spherical harmonics Y_lm on S^2.
///
/// Convention (docs/conventions.md): no Condon-Shortley phase. With P~_lm(theta) =
/// N_lm P_l^m(cos theta), N_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!), P_l^m >= 0 near the north pole:
///   Y_l0 = P~_l0,  Y_lm = sqrt(2) P~_lm cos(m phi),  Y_l,-m = sqrt(2) P~_lm sin(m phi)  (m > 0),
/// so that the integral of Y_lm Y_l'm' over S^2 is delta. Index of (l, m): l*l + l + m, so the
/// degrees 0..L fill the first (L+1)^2 columns. Computed by the standard three-term recurrences
/// on the normalised functions, stable to degree several hundred (tested to 60).
#include "atlas/core/types.h"

namespace atlas::basis {

inline constexpr int sh_count(int max_degree) { return (max_degree + 1) * (max_degree + 1); }
inline constexpr int sh_index(int l, int m) { return l * l + l + m; }

/// Normalised associated Legendre functions at one colatitude, for 0 <= m <= l <= L, packed at
/// l*(l+1)/2 + m: P = P~_lm(theta), dP = dP~_lm/dtheta, Q = P~_lm / sin(theta) for m >= 1
/// (finite at the poles, computed without dividing; Q is 0 for m = 0).
struct LegendreTable {
  int max_degree = 0;
  Eigen::VectorXd P, dP, Q;
  static int at(int l, int m) { return l * (l + 1) / 2 + m; }
};
LegendreTable legendre(int max_degree, double theta);

/// Values of all Y_lm, l <= L, at unit points: #P x (L+1)^2. Cost O(#P L^2).
Eigen::MatrixXd sh_values(int max_degree, const Points& points);

/// Y_lm and its frame derivatives at unit points, each #P x (L+1)^2:
/// d_theta = dY/dtheta, d_phi_sin = (1/sin theta) dY/dphi (finite at the poles).
/// Together with the local frame: grad Y = d_theta e_theta + d_phi_sin e_phi.
struct ShDerivatives {
  Eigen::MatrixXd Y, d_theta, d_phi_sin;
};
ShDerivatives sh_derivatives(int max_degree, const Points& points);

}  // namespace atlas::basis

#include "atlas/basis/real_sh.h"

#include <cmath>
#include <numbers>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::basis {

LegendreTable legendre(int L, double theta) {
  ATLAS_REQUIRE(L >= 0 && L <= 1000, "legendre: degree must be in [0, 1000], got " + std::to_string(L));
  LegendreTable t;
  t.max_degree = L;
  const int n = (L + 1) * (L + 2) / 2;
  t.P.setZero(n);
  t.dP.setZero(n);
  t.Q.setZero(n);
  const double x = std::cos(theta), s = std::sin(theta);
  const double p00 = 1.0 / std::sqrt(4.0 * std::numbers::pi);
  // Q_lm = P~_lm / sin(theta) obeys the same l-recurrence as P~_lm; seed Q_11 without sin.
  // P~_mm = sqrt((2m+1)/(2m)) sin(theta) P~_{m-1,m-1}, so Q_mm = sqrt((2m+1)/(2m)) P~_{m-1,m-1}.
  auto& P = t.P;
  auto& Q = t.Q;
  P[0] = p00;
  double pmm = p00;  // P~_mm
  for (int m = 0; m <= L; ++m) {
    if (m > 0) {
      const double c = std::sqrt((2.0 * m + 1.0) / (2.0 * m));
      Q[LegendreTable::at(m, m)] = c * pmm;  // uses P~_{m-1,m-1}
      pmm = c * s * pmm;
      P[LegendreTable::at(m, m)] = pmm;
    }
    if (m + 1 <= L) {
      const double c = std::sqrt(2.0 * m + 3.0);
      P[LegendreTable::at(m + 1, m)] = c * x * P[LegendreTable::at(m, m)];
      Q[LegendreTable::at(m + 1, m)] = c * x * Q[LegendreTable::at(m, m)];
    }
    for (int l = m + 2; l <= L; ++l) {
      const double a = std::sqrt((4.0 * l * l - 1.0) / (double(l) * l - double(m) * m));
      const double b = std::sqrt((double(l - 1) * (l - 1) - double(m) * m) / (4.0 * (l - 1) * (l - 1) - 1.0));
      P[LegendreTable::at(l, m)] = a * (x * P[LegendreTable::at(l - 1, m)] - b * P[LegendreTable::at(l - 2, m)]);
      Q[LegendreTable::at(l, m)] = a * (x * Q[LegendreTable::at(l - 1, m)] - b * Q[LegendreTable::at(l - 2, m)]);
    }
  }
  for (int l = 0; l <= L; ++l) Q[LegendreTable::at(l, 0)] = 0.0;
  // dP~_lm/dtheta = 1/2 [sqrt((l+m)(l-m+1)) P~_{l,m-1} - sqrt((l-m)(l+m+1)) P~_{l,m+1}], m >= 1
  // dP~_l0/dtheta = -sqrt(l(l+1)) P~_l1
  for (int l = 0; l <= L; ++l)
    for (int m = 0; m <= l; ++m) {
      const double up = m + 1 <= l ? P[LegendreTable::at(l, m + 1)] : 0.0;
      if (m == 0) {
        t.dP[LegendreTable::at(l, 0)] = -std::sqrt(double(l) * (l + 1)) * up;
      } else {
        const double dn = P[LegendreTable::at(l, m - 1)];
        t.dP[LegendreTable::at(l, m)] =
            0.5 * (std::sqrt(double(l + m) * (l - m + 1)) * dn - std::sqrt(double(l - m) * (l + m + 1)) * up);
      }
    }
  return t;
}

namespace {

template <bool kDerivs>
void eval(int L, const Points& pts, Eigen::MatrixXd& Y, Eigen::MatrixXd* dT, Eigen::MatrixXd* dPs) {
  ATLAS_REQUIRE(L >= 0 && L <= 1000, "sh_values: degree must be in [0, 1000], got " + std::to_string(L));
  const int n = sh_count(L);
  Y.resize(pts.rows(), n);
  if constexpr (kDerivs) {
    dT->resize(pts.rows(), n);
    dPs->resize(pts.rows(), n);
  }
  const double r2 = std::sqrt(2.0);
#pragma omp parallel for schedule(static)
  for (Eigen::Index p = 0; p < pts.rows(); ++p) {
    double theta, phi;
    sphere::to_spherical(pts.row(p).transpose(), theta, phi);
    const LegendreTable t = legendre(L, theta);
    for (int l = 0; l <= L; ++l) {
      const int a0 = LegendreTable::at(l, 0);
      Y(p, sh_index(l, 0)) = t.P[a0];
      if constexpr (kDerivs) {
        (*dT)(p, sh_index(l, 0)) = t.dP[a0];
        (*dPs)(p, sh_index(l, 0)) = 0.0;
      }
      for (int m = 1; m <= l; ++m) {
        const int a = LegendreTable::at(l, m);
        const double c = std::cos(m * phi), s = std::sin(m * phi);
        Y(p, sh_index(l, m)) = r2 * t.P[a] * c;
        Y(p, sh_index(l, -m)) = r2 * t.P[a] * s;
        if constexpr (kDerivs) {
          (*dT)(p, sh_index(l, m)) = r2 * t.dP[a] * c;
          (*dT)(p, sh_index(l, -m)) = r2 * t.dP[a] * s;
          (*dPs)(p, sh_index(l, m)) = -r2 * m * t.Q[a] * s;
          (*dPs)(p, sh_index(l, -m)) = r2 * m * t.Q[a] * c;
        }
      }
    }
  }
}

}  // namespace

Eigen::MatrixXd sh_values(int L, const Points& points) {
  Eigen::MatrixXd Y;
  eval<false>(L, points, Y, nullptr, nullptr);
  return Y;
}

ShDerivatives sh_derivatives(int L, const Points& points) {
  ShDerivatives d;
  eval<true>(L, points, d.Y, &d.d_theta, &d.d_phi_sin);
  return d;
}

}  // namespace atlas::basis

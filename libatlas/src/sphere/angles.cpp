// Compiled on its own (not in the module's unity build), with -fno-math-errno and
// -fno-trapping-math (libatlas/CMakeLists.txt): they let sqrt and the selects below vectorise and
// change no result, since no operation is reassociated or contracted. On x86-64 the function is
// cloned for AVX2 (without FMA, so both clones compute the same numbers).
#include "angles.h"

#include <numbers>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define ATLAS_ANGLES_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ATLAS_ANGLES_CLONES
#endif

namespace atlas::sphere::detail {
namespace {

// atan2(y, x) by the octant reduction to r = min / max in [0, 1], and to (min - max) / (min + max)
// in (-tan(pi/8), 0] above tan(pi/8); then atan r = r + r z g(z), z = r^2 <= tan^2(pi/8), with g
// the degree-10 Chebyshev fit of (atan(sqrt z) / sqrt z - 1) / z on [0, tan^2(pi/8)] (made with
// mpmath at 60 digits; its error, 3e-17, enters multiplied by z r: below 1e-17 r). Against
// std::atan2 on 2e7 random arguments (some tiny): at most 2 ulp apart, a quarter of them differ
// at all; zeros, axes and signs as std::atan2 gives them (atan2(-0, -1) = pi: phi uses it
// through [0, 2 pi) only).
inline double atan2_poly(double y, double x) {
  const double ax = __builtin_fabs(x), ay = __builtin_fabs(y);
  const double mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  const bool big = mn > 0.41421356237309503 * mx;  // tan(pi/8)
  const double num = big ? mn - mx : mn, den = big ? mn + mx : mx;
  const double r = num / (den > 0 ? den : 1.0);  // den = 0 only at x = y = 0, where num = 0
  const double z = r * r;
  double g = -0.01917688711906226;
  g = g * z + 0.03923165829558719;
  g = g * z - 0.0508544973794026;
  g = g * z + 0.0585814891280221;
  g = g * z - 0.06664511447381948;
  g = g * z + 0.07692183190826087;
  g = g * z - 0.09090904578123903;
  g = g * z + 0.11111111015256361;
  g = g * z - 0.14285714284666542;
  g = g * z + 0.1999999999999552;
  g = g * z - 0.3333333333333333;
  double a = r + r * z * g;
  a = big ? a + std::numbers::pi / 4 : a;
  a = ay > ax ? std::numbers::pi / 2 - a : a;
  a = x < 0 ? std::numbers::pi - a : a;
  return y < 0 ? -a : a;
}

}  // namespace

ATLAS_ANGLES_CLONES void grid_coordinates(const double* q, int n, double dtheta, double dphi, double* t, double* u) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
#pragma omp simd
  for (int p = 0; p < n; ++p) {
    const double x = q[3 * p], y = q[3 * p + 1], z = q[3 * p + 2];
    const double theta = atan2_poly(__builtin_sqrt(x * x + y * y), z);
    double phi = atan2_poly(y, x);
    phi = phi < 0 ? phi + two_pi : phi;
    phi = phi >= two_pi ? 0.0 : phi;
    t[p] = theta / dtheta - 0.5;
    u[p] = phi / dphi;
  }
}

}  // namespace atlas::sphere::detail

// Compiled on its own (not in the module's unity build), with -fno-math-errno and
// -fno-trapping-math (libatlas/CMakeLists.txt): they let sqrt vectorise and change no result,
// since no operation is reassociated or contracted. On x86-64 the function is cloned for AVX2
// (without FMA, so both clones compute the same numbers).
#include "untangle_terms.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define ATLAS_TERMS_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ATLAS_TERMS_CLONES
#endif

namespace atlas::param::detail {

namespace {

// The scalar formula of sphere_untangle.cpp's energy, written out in the order in which Eigen
// evaluates it there: a dot product or squared norm of 3-vectors is (x + y) + z, a cross product
// (b1 c2 - b2 c1, b2 c0 - b0 c2, b0 c1 - b1 c0).
template <bool Gradient>
inline __attribute__((always_inline)) void terms(const TermBlock& in, int n, double eps, double theta, double* term,
                                                 double (*ga)[kTermBlock], double (*gb)[kTermBlock], double (*gc)[kTermBlock]) {
  const double eps2 = eps * eps, w_t = 1 - theta, theta2 = theta * 2;
#pragma omp simd
  for (int f = 0; f < n; ++f) {
    const double a0 = in.a[0][f], a1 = in.a[1][f], a2 = in.a[2][f];
    const double b0 = in.b[0][f], b1 = in.b[1][f], b2 = in.b[2][f];
    const double c0 = in.c[0][f], c1 = in.c[1][f], c2 = in.c[2][f];
    const double e10 = b0 - a0, e11 = b1 - a1, e12 = b2 - a2;
    const double e20 = c0 - a0, e21 = c1 - a1, e22 = c2 - a2;
    const double s = in.s[f], q11 = in.q11[f], q12 = in.q12[f], q22 = in.q22[f], area = in.area[f], det = in.det[f];
    const double n1 = (e10 * e10 + e11 * e11) + e12 * e12;
    const double n2 = (e20 * e20 + e21 * e21) + e22 * e22;
    const double d12 = (e10 * e20 + e11 * e21) + e12 * e22;
    const double T = ((n1 * q22 - 2 * d12 * q12) + n2 * q11) * s;
    const double bc0 = b1 * c2 - b2 * c1, bc1 = b2 * c0 - b0 * c2, bc2 = b0 * c1 - b1 * c0;
    const double D = ((a0 * bc0 + a1 * bc1) + a2 * bc2) / det;
    const double root = __builtin_sqrt(eps2 + D * D);
    const double X = 0.5 * (D + root);
    const double num = w_t * T + theta * (D * D + 1);
    term[f] = area * num / X;
    if constexpr (Gradient) {
      const double dX = X / root;
      const double dE_dT = area * w_t / X;
      const double dE_dD = area * (theta2 * D / X - num / (X * X) * dX);
      const double k2 = 2 * s, kd = dE_dD / det;
      const double t10 = k2 * (q22 * e10 - q12 * e20), t11 = k2 * (q22 * e11 - q12 * e21), t12 = k2 * (q22 * e12 - q12 * e22);
      const double t20 = k2 * (q11 * e20 - q12 * e10), t21 = k2 * (q11 * e21 - q12 * e11), t22 = k2 * (q11 * e22 - q12 * e12);
      const double ca0 = c1 * a2 - c2 * a1, ca1 = c2 * a0 - c0 * a2, ca2 = c0 * a1 - c1 * a0;
      const double ab0 = a1 * b2 - a2 * b1, ab1 = a2 * b0 - a0 * b2, ab2 = a0 * b1 - a1 * b0;
      ga[0][f] = dE_dT * (-t10 - t20) + kd * bc0;
      ga[1][f] = dE_dT * (-t11 - t21) + kd * bc1;
      ga[2][f] = dE_dT * (-t12 - t22) + kd * bc2;
      gb[0][f] = dE_dT * t10 + kd * ca0;
      gb[1][f] = dE_dT * t11 + kd * ca1;
      gb[2][f] = dE_dT * t12 + kd * ca2;
      gc[0][f] = dE_dT * t20 + kd * ab0;
      gc[1][f] = dE_dT * t21 + kd * ab1;
      gc[2][f] = dE_dT * t22 + kd * ab2;
    }
  }
}

}  // namespace

ATLAS_TERMS_CLONES void face_terms(const TermBlock& in, int n, double eps, double theta, bool gradient, double* term,
                                   double (*ga)[kTermBlock], double (*gb)[kTermBlock], double (*gc)[kTermBlock]) {
  if (gradient) terms<true>(in, n, eps, theta, term, ga, gb, gc);
  else terms<false>(in, n, eps, theta, term, ga, gb, gc);
}

}  // namespace atlas::param::detail

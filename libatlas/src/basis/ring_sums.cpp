#include "ring_sums.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
// target "avx2" does not enable FMA, so no product is fused into a sum: both clones compute the
// same roundings (and -ffp-contract has nothing to contract)
#define ATLAS_RING_SUMS_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ATLAS_RING_SUMS_CLONES
#endif

namespace atlas::basis::detail {
namespace {

// B sums held in registers over the whole ring (B independent chains hide the add latency)
template <int B>
[[gnu::always_inline]] inline void fourier_block(int np, int stride, const double* cs, const double* u, double* out) {
  double acc[B] = {};
  for (int j = 0; j < np; ++j) {
    const double uj = u[j];
    const double* c = cs + j * stride;
#pragma GCC unroll 24
    for (int k = 0; k < B; ++k) acc[k] += uj * c[k];
  }
  for (int k = 0; k < B; ++k) out[k] = acc[k];
}

// B nodes held in registers over all orders m
template <int B>
[[gnu::always_inline]] inline void synthesis_block(int np, int nm, const double* cos_t, const double* sin_t,
                                                   const double* a, const double* b, double* v) {
  double acc[B] = {};
  for (int m = 0; m < nm; ++m) {
    const double am = a[m], bm = b[m];
    const double* co = cos_t + m * np;
    const double* si = sin_t + m * np;
#pragma GCC unroll 16
    for (int k = 0; k < B; ++k) acc[k] += am * co[k] + bm * si[k];
  }
  for (int k = 0; k < B; ++k) v[k] = acc[k];
}

}  // namespace

ATLAS_RING_SUMS_CLONES void ring_fourier_sums(int np, int rows, int stride, const double* cs, const double* u,
                                              double* out) {
  int k0 = 0;
  for (; k0 + 24 <= rows; k0 += 24) fourier_block<24>(np, stride, cs + k0, u, out + k0);
  for (; k0 + 8 <= rows; k0 += 8) fourier_block<8>(np, stride, cs + k0, u, out + k0);
}

ATLAS_RING_SUMS_CLONES void ring_synthesis(int np, int nm, const double* cos_t, const double* sin_t, const double* a,
                                           const double* b, double* v) {
  int j0 = 0;
  for (; j0 + 16 <= np; j0 += 16) synthesis_block<16>(np, nm, cos_t + j0, sin_t + j0, a, b, v + j0);
  for (; j0 + 2 <= np; j0 += 2) synthesis_block<2>(np, nm, cos_t + j0, sin_t + j0, a, b, v + j0);
}

}  // namespace atlas::basis::detail

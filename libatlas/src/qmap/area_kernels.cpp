#include "area_kernels.h"

#include <cmath>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
// target "avx2" does not enable FMA: both clones compute the same roundings
#define ATLAS_AREA_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ATLAS_AREA_CLONES
#endif

namespace atlas::qmap::detail {

ATLAS_AREA_CLONES void ring_area_factor(int n, const double* up, const double* mid, const double* dn, double st,
                                        double sp, double inv_s, double* af) {
#pragma omp simd
  for (int j = 0; j < n; ++j) {
    const double* u = up + 3 * j;
    const double* m = mid + 3 * j;
    const double* d = dn + 3 * j;
    // f_theta and f_phi by central differences, as sphere::diff_theta and diff_phi
    const double tx = (d[0] - u[0]) * st, ty = (d[1] - u[1]) * st, tz = (d[2] - u[2]) * st;
    const double px = (m[3] - m[-3]) * sp, py = (m[4] - m[-2]) * sp, pz = (m[5] - m[-1]) * sp;
    // Eigen's cross product, times 1 / sin, and its norm (the squares summed x, y, z in order)
    const double cx = (ty * pz - tz * py) * inv_s, cy = (tz * px - tx * pz) * inv_s, cz = (tx * py - ty * px) * inv_s;
    af[j] = std::sqrt(cx * cx + cy * cy + cz * cz);
  }
}

ATLAS_AREA_CLONES void ring_area_normals(int n, const double* ft, const double* fp, double inv_s, double min_area,
                                         double* a, double* area, double* clamped, double* sqrt_area) {
#pragma omp simd
  for (int k = 0; k < n; ++k) {
    const double* t = ft + 3 * k;
    const double* p = fp + 3 * k;
    const double ax = (t[1] * p[2] - t[2] * p[1]) * inv_s, ay = (t[2] * p[0] - t[0] * p[2]) * inv_s,
                 az = (t[0] * p[1] - t[1] * p[0]) * inv_s;
    a[3 * k] = ax;
    a[3 * k + 1] = ay;
    a[3 * k + 2] = az;
    const double r = std::sqrt(ax * ax + ay * ay + az * az);
    const double c = r < min_area ? min_area : r;  // std::max(r, min_area)
    area[k] = r;
    clamped[k] = c;
    sqrt_area[k] = std::sqrt(c);
  }
}

ATLAS_AREA_CLONES void cross_weighted(int n, const double* w, const double* fp, const double* ft, const double* beta,
                                      double* A, double* B) {
#pragma omp simd
  for (int k = 0; k < n; ++k) {
    const double* p = fp + 3 * k;
    const double* t = ft + 3 * k;
    const double* b = beta + 3 * k;
    const double wk = w[k];
    A[3 * k] = wk * (p[1] * b[2] - p[2] * b[1]);
    A[3 * k + 1] = wk * (p[2] * b[0] - p[0] * b[2]);
    A[3 * k + 2] = wk * (p[0] * b[1] - p[1] * b[0]);
    B[3 * k] = wk * (b[1] * t[2] - b[2] * t[1]);
    B[3 * k + 1] = wk * (b[2] * t[0] - b[0] * t[2]);
    B[3 * k + 2] = wk * (b[0] * t[1] - b[1] * t[0]);
  }
}

}  // namespace atlas::qmap::detail

#pragma once
// Internal to the basis module: the azimuthal sums of the harmonic transforms (tangent_transform.cpp)
// over one ring of the grid, compiled on their own with a vectorised clone for AVX2 (no FMA).
// Every output is a sum of the same products in the same order on any CPU, so the numbers do not
// depend on which clone runs (nor on the thread count: each call is one ring). The project is
// compiled with -ffp-contract=off, so a -march with FMA (ATLAS_NATIVE) fuses no product either.

namespace atlas::basis::detail {

/// Row padding of the (cos, sin) table that ring_fourier_sums reads: rows come in blocks of this.
constexpr int kFourierBlock = 8;

/// out[k] = sum over j = 0 .. np - 1, in order, of u[j] * cs[j * stride + k], for k = 0 .. rows - 1
/// (rows a multiple of kFourierBlock, at most stride). cs is the interleaved table (cos m phi_j,
/// sin m phi_j) of the ring's columns, one row of `stride` entries per column.
void ring_fourier_sums(int np, int rows, int stride, const double* cs, const double* u, double* out);

/// v[j] = sum over m = 0 .. nm - 1, in order, of (a[m] cos_t[m * np + j] + b[m] sin_t[m * np + j]),
/// for j = 0 .. np - 1 (cos_t, sin_t: the tables (cos m phi_j, sin m phi_j), contiguous in j);
/// np even, as every Grid's n_phi is.
void ring_synthesis(int np, int nm, const double* cos_t, const double* sin_t, const double* a, const double* b,
                    double* v);

}  // namespace atlas::basis::detail

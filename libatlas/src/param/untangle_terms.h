#pragma once
// The per-face terms of the untangling energy (sphere_untangle.cpp) for a block of faces, in
// vectorised loops (untangle_terms.cpp). Internal to the param module.
namespace atlas::param::detail {

constexpr int kTermBlock = 64;  ///< faces per block

/// A block of faces in structure-of-arrays form: the corners a, b, c (unit vectors) and the
/// reference constants of each face (sphere_untangle.cpp, RefFace).
struct TermBlock {
  double a[3][kTermBlock], b[3][kTermBlock], c[3][kTermBlock];
  double q11[kTermBlock], q12[kTermBlock], q22[kTermBlock], area[kTermBlock], det[kTermBlock], s[kTermBlock];
};

/// For faces 0..n-1 of the block: term[f] = area num / chi(D, eps), and with `gradient` its
/// derivatives with respect to the three corners, ga/gb/gc[k][f] (k = x, y, z). Every value is
/// what the scalar formula of sphere_untangle.cpp gives, operation for operation (no
/// reassociation, no contraction), so the energy is the same to the last bit.
void face_terms(const TermBlock& in, int n, double eps, double theta, bool gradient, double* term,
                double (*ga)[kTermBlock], double (*gb)[kTermBlock], double (*gc)[kTermBlock]);

}  // namespace atlas::param::detail

#pragma once
/// Orthonormal basis of tangent vector fields on S^2 built from spherical harmonics.
///
/// For l = 1..L, m = -l..l two unit-L2 fields (docs/conventions.md):
///   gradient type  b = grad Y_lm / sqrt(l(l+1)),          div b = -sqrt(l(l+1)) Y_lm
///   curl type      b = e_r x grad Y_lm / sqrt(l(l+1)),    div b = 0
/// M = 2 L (L+2) fields in all. Field number k = 2 (l*l + l + m - 1) + (curl ? 1 : 0), so the
/// fields of degree <= L' < L are the first 2 L'(L'+2): a coarse-to-fine schedule uses prefixes.
/// Fields are stored in Cartesian components (no frame singularity at the poles).
#include "atlas/sphere/grid.h"

namespace atlas::basis {

enum class FieldKind { Gradient, Curl };

struct FieldIndex {
  int l = 1, m = 0;
  FieldKind kind = FieldKind::Gradient;
};

inline constexpr int tangent_basis_size(int max_degree) { return 2 * max_degree * (max_degree + 2); }
inline constexpr int field_number(int l, int m, FieldKind kind) {
  return 2 * (l * l + l + m - 1) + (kind == FieldKind::Curl ? 1 : 0);
}
FieldIndex field_index(int k);

/// All M fields at arbitrary unit points, analytically: (3 #P) x M, row 3p + c holds the
/// Cartesian component c at point p. Cost O(#P L^2). Used for landmark constraints.
Eigen::MatrixXd tangent_fields_at(int max_degree, const Points& points);

/// The field sum_k c_k b_k (the first c.size() fields) at arbitrary unit points, #P x 3 Cartesian.
/// The same numbers as tangent_fields_at(L, points) * c without the (3 #P) x M matrix: O(#P L^2).
Points tangent_field_at(int max_degree, const Eigen::VectorXd& c, const Points& points);

/// The basis tabulated on a grid (precomputed once, reused by every registration iteration).
/// Memory: 4 M #N doubles (77 MB for L = 10 on the default grid).
class TangentBasis {
 public:
  /// @throws InvalidArgument unless 1 <= max_degree <= 100.
  TangentBasis(const sphere::Grid& grid, int max_degree);

  const sphere::Grid& grid() const { return grid_; }
  int max_degree() const { return max_degree_; }
  int size() const { return static_cast<int>(fields_.cols()); }

  /// Field k as #N x 3 Cartesian values.
  Points field(int k) const;
  /// Analytic divergence of field k (#N).
  Eigen::VectorXd divergence(int k) const { return div_.col(k); }
  /// All fields: (3 #N) x M, column k = field k flattened node-major (x0 y0 z0 x1 ...).
  const Eigen::MatrixXd& fields() const { return fields_; }
  /// All divergences: #N x M.
  const Eigen::MatrixXd& divergences() const { return div_; }

  /// v = sum_k c_k b_k for the first c.size() fields (#N x 3).
  Points combine(const Eigen::VectorXd& c) const;
  /// c_k = <u, b_k> (grid quadrature) for the first `count` fields (all when count < 0).
  Eigen::VectorXd project(const Points& u, int count = -1) const;
  /// Discrete Gram matrix <b_i, b_j> (M x M).
  Eigen::MatrixXd gram() const;

 private:
  sphere::Grid grid_;
  int max_degree_;
  Eigen::MatrixXd fields_;  // 3N x M
  Eigen::MatrixXd div_;     // N x M
};

}  // namespace atlas::basis

#pragma once
// Internal to shape_space: a finite-dimensional space of tangent fields on a grid,
//   B c = sum_{l <= L, m, d} c_{lm,d} Y_lm e_d + sum_j c_j X_j,
// the real spherical harmonics of degree <= L in each coordinate (the offsets of path
// straightening, l = 0 being the translations) plus a few given fields X_j. Coefficients: the
// harmonic ones as an nY x 3 block (column-major, coordinate outer), then one per extra field.
#include <vector>

#include "atlas/basis/tangent_transform.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/sphere/grid.h"

namespace atlas::shape_space::detail {

class FieldSpace {
 public:
  FieldSpace(const sphere::Grid& grid, int degree, std::vector<Points> extra);
  int size() const { return 3 * nY_ + static_cast<int>(extra_.size()); }
  int harmonics() const { return nY_; }
  /// B c, #N x 3.
  Points synthesise(const Eigen::VectorXd& c) const;
  /// B^T W u: the weighted inner products of u with every basis field.
  Eigen::VectorXd analyse(const Points& u) const;
  /// The Gram matrix (dQ B)^T W (dQ B) of the basis pushed forward by D (size x size), and the
  /// pushed-forward columns' squared norms on its diagonal. O(size N + size^2 N).
  /// normalised: the basis pushed forward by d(Q o normalise) instead (D.apply_normalised).
  Eigen::MatrixXd metric_gram(const qmap::QDerivative& D, bool normalised = false) const;

 private:
  const sphere::Grid* grid_;
  int L_, nY_;
  basis::TangentTransform tr_;
  std::vector<Points> extra_;
};

}  // namespace atlas::shape_space::detail

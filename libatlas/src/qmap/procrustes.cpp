#include "atlas/qmap/procrustes.h"

#include <Eigen/SVD>
#include <string>

#include "atlas/core/error.h"

namespace atlas::qmap {
namespace {

Rotation rotation_from_cross(const Eigen::Matrix3d& A) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (U * V.transpose()).determinant() < 0 ? -1.0 : 1.0;
  return U * D * V.transpose();
}

}  // namespace

Rotation optimal_rotation(const Points& x, const Points& y, const Eigen::VectorXd& w) {
  ATLAS_REQUIRE(x.rows() == y.rows(), "optimal_rotation: point sets differ in size (" + std::to_string(x.rows()) +
                                          " vs " + std::to_string(y.rows()) + ")");
  ATLAS_REQUIRE(w.size() == 0 || w.size() == x.rows(), "optimal_rotation: weights do not match the points");
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < x.rows(); ++k)
    A += (w.size() ? w[k] : 1.0) * x.row(k).transpose() * y.row(k);
  return rotation_from_cross(A);
}

Rotation optimal_rotation(const sphere::Grid& g, const Points& q1, const Points& q2) {
  ATLAS_REQUIRE(q1.rows() == g.size() && q2.rows() == g.size(), "optimal_rotation: fields do not match the grid");
  return optimal_rotation(q1, q2, g.weights());
}

Points rotate(const Rotation& O, const Points& x) { return x * O.transpose(); }

}  // namespace atlas::qmap

#include "field_space.h"

#include <algorithm>

#include "atlas/basis/real_sh.h"
#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::shape_space::detail {

FieldSpace::FieldSpace(const sphere::Grid& grid, int degree, std::vector<Points> extra)
    : grid_(&grid), L_(degree), nY_(basis::sh_count(degree)), tr_(grid, std::max(degree, 1)), extra_(std::move(extra)) {
  ATLAS_REQUIRE(degree >= 0 && degree <= 30, "FieldSpace: degree must be in [0, 30]");
  for (const Points& x : extra_) ATLAS_REQUIRE(x.rows() == grid.size(), "FieldSpace: an extra field does not match the grid");
}

Points FieldSpace::synthesise(const Eigen::VectorXd& c) const {
  ATLAS_REQUIRE(c.size() == size(), "FieldSpace::synthesise: wrong coefficient count");
  const Eigen::Map<const Eigen::MatrixXd> C(c.data(), nY_, 3);
  Points out = tr_.synthesise_scalar(C, L_);
  for (size_t j = 0; j < extra_.size(); ++j) out += c[3 * nY_ + static_cast<Eigen::Index>(j)] * extra_[j];
  return out;
}

Eigen::VectorXd FieldSpace::analyse(const Points& u) const {
  ATLAS_REQUIRE(u.rows() == grid_->size(), "FieldSpace::analyse: the field does not match the grid");
  Eigen::VectorXd out(size());
  Eigen::Map<Eigen::MatrixXd>(out.data(), nY_, 3) = tr_.analyse_scalar(Eigen::MatrixXd(u), L_);
  for (size_t j = 0; j < extra_.size(); ++j) out[3 * nY_ + static_cast<Eigen::Index>(j)] = sphere::inner(*grid_, extra_[j], u);
  return out;
}

Eigen::MatrixXd FieldSpace::metric_gram(const qmap::QDerivative& D, bool normalised) const {
  const sphere::Grid& g = *grid_;
  const int n = size(), N = g.size();
  const Eigen::MatrixXd Y = basis::sh_values(L_, g.points());  // N x nY
  // A: column j = sqrt(w) dQ[B e_j], flattened node-major (x0 y0 z0 x1 ...)
  Eigen::MatrixXd A(3 * N, n);
  const Eigen::VectorXd sw = g.weights().cwiseSqrt();
  for (int j = 0; j < n; ++j) {
    Points col = Points::Zero(N, 3);
    if (j < 3 * nY_) col.col(j / nY_) = Y.col(j % nY_);
    else col = extra_[static_cast<size_t>(j - 3 * nY_)];
    const Points p = normalised ? D.apply_normalised(col) : D.apply(col);
    for (int k = 0; k < N; ++k)
      for (int d = 0; d < 3; ++d) A(3 * k + d, j) = sw[k] * p(k, d);
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  K.selfadjointView<Eigen::Lower>().rankUpdate(A.transpose());
  return K.selfadjointView<Eigen::Lower>();
}

}  // namespace atlas::shape_space::detail

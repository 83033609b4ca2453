#include "atlas/registration/constrained_basis.h"

#include <Eigen/SVD>
#include <string>

#include "atlas/basis/tangent_basis.h"
#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::registration {

ConstrainedBasis constrained_basis(int L, const Points& lm) {
  const int M = basis::tangent_basis_size(L);
  const Eigen::Index n = lm.rows();
  ConstrainedBasis out;
  out.max_degree = L;
  if (n == 0) {
    out.null_space = Eigen::MatrixXd::Identity(M, M);
    out.projector = out.null_space;
    return out;
  }
  if (2 * n >= M)
    throw NumericalError("constrained_basis: " + std::to_string(n) + " landmarks leave no freedom at degree " +
                         std::to_string(L) + " (" + std::to_string(M) + " fields); raise the degree");
  const Eigen::MatrixXd B = basis::tangent_fields_at(L, lm);  // 3n x M
  Eigen::MatrixXd C(2 * n, M);
  for (Eigen::Index k = 0; k < n; ++k) {
    Vec3 t1, t2;
    sphere::tangent_frame(lm.row(k).normalized().transpose(), t1, t2);
    C.row(2 * k) = t1.transpose() * B.middleRows(3 * k, 3);
    C.row(2 * k + 1) = t2.transpose() * B.middleRows(3 * k, 3);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  out.conditioning = s[s.size() - 1] / s[0];
  if (out.conditioning < 1e-8)
    throw NumericalError("constrained_basis: landmark constraints are degenerate at degree " + std::to_string(L) +
                         " (landmarks too close together; sigma ratio " + std::to_string(out.conditioning) + ")");
  out.null_space = svd.matrixV().rightCols(M - 2 * n);
  out.projector = out.null_space * out.null_space.transpose();
  return out;
}

}  // namespace atlas::registration

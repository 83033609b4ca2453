#pragma once
/// Fast analysis and synthesis in the tangent basis (basis/tangent_basis.h) on a grid, by
/// separation of variables: a discrete Fourier sum in azimuth on every ring, then Legendre sums
/// per order. Same quadrature and the same numbers as the dense TangentBasis (to round-off), at a
/// cost of O(N L) instead of O(N L^2) and with no (3N x M) matrix in memory.
///
/// Fields are given by their frame components (theta, phi) at the nodes: for a tangent field u,
/// u_theta = u . e_theta, u_phi = u . e_phi.
#include "atlas/sphere/grid.h"

namespace atlas::basis {

class TangentTransform {
 public:
  /// Tables for degrees <= max_degree on `grid`. Memory O(n_theta L^2 + n_phi L).
  /// @throws InvalidArgument unless 1 <= max_degree <= 100.
  TangentTransform(const sphere::Grid& grid, int max_degree);

  int max_degree() const { return L_; }
  const sphere::Grid& grid() const { return grid_; }

  /// c_k = <u, b_k> + integral of h div(b_k), for the 2 L (L+2) fields of degree <= L (field
  /// numbering of tangent_basis.h). h may be null (then only <u, b_k>). With h = 1/2 r.q and
  /// u = sum_d r_d grad q_d this is the continuum registration gradient of docs/registration.md.
  /// Deterministic: rings are reduced in a fixed order whatever the thread count.
  Eigen::VectorXd analyse(const Eigen::VectorXd& u_theta, const Eigen::VectorXd& u_phi, const Eigen::VectorXd* h,
                          int L) const;

  /// v = sum_k a_k b_k for the first a.size() = 2 L (L+2) fields; frame components per node.
  void synthesise(const Eigen::VectorXd& a, int L, Eigen::VectorXd& v_theta, Eigen::VectorXd& v_phi) const;

  /// Scalar harmonics with the same tables: c_lm = sum_k w_k u_k Y_lm(s_k) for the (L+1)^2
  /// harmonics of degree <= L (index l*l + l + m), and u = sum c_lm Y_lm at the nodes.
  /// Each column of U (#N x C) is transformed separately.
  Eigen::MatrixXd analyse_scalar(const Eigen::MatrixXd& U, int L) const;
  Eigen::MatrixXd synthesise_scalar(const Eigen::MatrixXd& C, int L) const;

 private:
  sphere::Grid grid_;
  int L_;
  Eigen::MatrixXd cs_;               // 2(L+1) (zero-padded) x n_phi: (cos m phi, sin m phi) pairs, contiguous per node (the analyses' inner loop)
  Eigen::MatrixXd cos_t_, sin_t_;    // n_phi x (L+1), contiguous in phi (the syntheses' inner loop)
  Eigen::MatrixXd P_, dP_, Q_;       // n_theta x (L+1)(L+2)/2
};

}  // namespace atlas::basis

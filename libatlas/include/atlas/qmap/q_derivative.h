#pragma once
/// The differential of the discrete q-map Q(f) = sqrt(|a|) f (qmap/surface.h) and its exact
/// adjoint in the grid inner product <x, y> = sum_k w_k x_k . y_k:
///   dQ_f[df] = sqrt(|a|) df + f (n . da) / (2 sqrt(|a|)),  da = (df_theta x f_phi + f_theta x df_phi) / sin(theta),
/// with n = a / |a| and the same central differences (ghost rows) as Q itself, so that
/// <u, dQ_f[df]> = <dQ_f^*[u], df> holds to round-off. Also the derivative of the area factor,
/// d|a|_f[df] = n . da, and its adjoint (the gradients of the area and the centroid).
/// |a| is clamped below at 1e-12 in the divisions (never in Q). Cost O(N) each.
#include "atlas/sphere/grid.h"

namespace atlas::qmap {

/// The linearisation of Q at one surface f: f's derivatives, area normal and area factor are
/// tabulated once (O(N) memory), so that many dQ_f applications (a Krylov solve, a Gram matrix)
/// pay only for the field they are applied to. Copies the grid reference: the grid must outlive it.
class QDerivative {
 public:
  /// @throws InvalidArgument when f does not match the grid.
  QDerivative(const sphere::Grid& grid, const Points& f);

  const sphere::Grid& grid() const { return *grid_; }
  const Points& surface() const { return f_; }
  /// |a| at every node (#N), unclamped.
  const Eigen::VectorXd& area_factor() const { return area_; }
  /// The central differences f_theta, f_phi (#N x 3 each; sphere::diff_theta / diff_phi of f).
  const Points& f_theta() const { return ft_; }
  const Points& f_phi() const { return fp_; }

  /// dQ_f[df], #N x 3.
  Points apply(const Points& df) const;
  /// dQ_f^*[u], #N x 3 (adjoint in the weighted grid inner product).
  Points adjoint(const Points& u) const;
  /// d|a|_f[df] = n . da, #N.
  Eigen::VectorXd area_factor_derivative(const Points& df) const;
  /// The adjoint of d|a|_f applied to rho (#N): the field u (#N x 3) with
  /// <u, df> = sum_k w_k rho_k d|a|_f[df]_k for every df.
  Points area_factor_adjoint(const Eigen::VectorXd& rho) const;

  /// The derivative of Q o normalise (qmap/surface.h) at this surface, which must be normalised
  /// (centroid 0, area 1): d(Q o N)_f[h] = dQ_f[P_f h] with P_f h = h - dc_f[h] - f dA_f[h] / 2
  /// (the variation of the centred, unit-area surface; P_f kills translations and f itself).
  /// At a raw surface G with normalise(G) = f and area s^2 it is this divided by s. #N x 3, O(N).
  Points apply_normalised(const Points& h) const;
  /// Its adjoint in the grid inner product: P_f^* dQ_f^*[u], #N x 3, one pass like adjoint().
  Points adjoint_normalised(const Points& u) const;
  /// P_f h alone (the derivative of normalise at the normalised f), #N x 3.
  Points normalise_derivative(const Points& h) const;

 private:
  // d|a|[h], dc[h] and dA[h] at a normalised f (for the two derivatives of normalise)
  void constraint_variations(const Points& h, Eigen::VectorXd& da, Eigen::RowVector3d& dc, double& dA) const;
  // the adjoint of df -> beta . da (beta #N x 3): sum_k w_k beta_k . da_k = sum_k (dt + dp)_k . df_k
  void through_da(const Points& beta, Points& dt, Points& dp) const;
  const sphere::Grid* grid_;
  Points f_, ft_, fp_, a_;  // f, its derivatives, the area normal a
  Eigen::VectorXd area_, clamped_, sqrt_area_;  // |a|, max(|a|, 1e-12), its square root
};

/// dQ_f[df], #N x 3 (QDerivative(g, f).apply(df)).
Points dq(const sphere::Grid& g, const Points& f, const Points& df);
/// dQ_f^*[u], #N x 3 (QDerivative(g, f).adjoint(u)).
Points dq_adjoint(const sphere::Grid& g, const Points& f, const Points& u);

}  // namespace atlas::qmap

#include "atlas/qmap/q_derivative.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"
#include "area_kernels.h"

namespace atlas::qmap {
namespace {
constexpr double kMinArea = 1e-12;

// Transposes of the central differences of sphere/grid_ops.h (plain, unweighted sums), written
// as gathers so that every output node is computed independently (parallel, deterministic).
// D_theta f (i, j) = (f(dn) - f(up)) s with up/dn the ghost-aware neighbours; hence
// (D_theta^T A)(n) = s (sum of A over nodes whose dn is n - sum over nodes whose up is n).
Points diff_theta_t(const sphere::Grid& g, const Points& A) {
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dtheta());
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    if (i > 0 && i < nt - 1) {
      // an interior ring: the node below minus the node above, (0 + A(i-1)) - A(i+1) as the
      // general case below sums it (the same numbers), without its branches
      const double* up = A.data() + 3 * static_cast<Eigen::Index>(g.index(i - 1, 0));
      const double* dn = A.data() + 3 * static_cast<Eigen::Index>(g.index(i + 1, 0));
      double* o = out.data() + 3 * static_cast<Eigen::Index>(g.index(i, 0));
      for (int c = 0; c < 3 * np; ++c) o[c] = ((0.0 + up[c]) - dn[c]) * s;  // 0.0 + keeps the sign of a zero
      continue;
    }
    for (int j = 0; j < np; ++j) {
      const int jo = g.across_pole(j);
      double acc[3] = {0, 0, 0};
      auto add = [&](int k, double sign) {
        for (int c = 0; c < 3; ++c) acc[c] += sign * A(k, c);
      };
      // nodes whose dn is (i, j)
      if (i > 0) add(g.index(i - 1, j), 1.0);
      if (i == nt - 1) add(g.index(nt - 1, jo), 1.0);
      // nodes whose up is (i, j)
      if (i < nt - 1) add(g.index(i + 1, j), -1.0);
      if (i == 0) add(g.index(0, jo), -1.0);
      const int k = g.index(i, j);
      for (int c = 0; c < 3; ++c) out(k, c) = acc[c] * s;
    }
  }
  return out;
}

Points diff_phi_t(const sphere::Grid& g, const Points& B) {
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dphi());
  Points out(g.size(), 3);
  // (D^T B)_j = (B_{j-1} - B_{j+1}) s, periodic
  // within a ring (contiguous) a flat loop over its numbers, the two seam columns on their own
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    const Eigen::Index r = 3 * static_cast<Eigen::Index>(g.index(i, 0));
    const double* b = B.data() + r;
    double* o = out.data() + r;
    for (int c = 0; c < 3; ++c) {  // j = 0 and j = np - 1
      o[c] = (b[3 * (np - 1) + c] - b[3 + c]) * s;
      o[3 * (np - 1) + c] = (b[3 * (np - 2) + c] - b[c]) * s;
    }
    for (int e = 3; e < 3 * (np - 1); ++e) o[e] = (b[e - 3] - b[e + 3]) * s;
  }
  return out;
}
}  // namespace

QDerivative::QDerivative(const sphere::Grid& g, const Points& f) : grid_(&g), f_(f) {
  ATLAS_REQUIRE(f.rows() == g.size(), "QDerivative: the surface does not match the grid");
  ft_ = sphere::diff_theta(g, f);
  fp_ = sphere::diff_phi(g, f);
  a_.resize(g.size(), 3);
  area_.resize(g.size());
  clamped_.resize(g.size());
  sqrt_area_.resize(g.size());
  // a = (ft x fp) / sin, |a|, max(|a|, kMinArea) and its root, ring by ring (area_kernels.h)
#pragma omp parallel for schedule(static)
  for (int i = 0; i < g.n_theta(); ++i) {
    const Eigen::Index k = g.index(i, 0);
    detail::ring_area_normals(g.n_phi(), ft_.data() + 3 * k, fp_.data() + 3 * k, 1.0 / g.sin_theta()[i], kMinArea,
                              a_.data() + 3 * k, area_.data() + k, clamped_.data() + k, sqrt_area_.data() + k);
  }
}

Eigen::VectorXd QDerivative::area_factor_derivative(const Points& df) const {
  const sphere::Grid& g = *grid_;
  ATLAS_REQUIRE(df.rows() == g.size(), "QDerivative: the field does not match the grid");
  const Points dft = sphere::diff_theta(g, df), dfp = sphere::diff_phi(g, df);
  Eigen::VectorXd out(g.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < g.n_theta(); ++i)  // ring by ring: no integer division per node
    for (int k = i * g.n_phi(), end = k + g.n_phi(); k < end; ++k) {
      const double inv_s = 1.0 / g.sin_theta()[i];
      const Vec3 da = (Vec3(dft.row(k)).cross(Vec3(fp_.row(k))) + Vec3(ft_.row(k)).cross(Vec3(dfp.row(k)))) * inv_s;
      out[k] = Vec3(a_.row(k)).dot(da) / clamped_[k];
    }
  return out;
}

Points QDerivative::apply(const Points& df) const {
  ATLAS_REQUIRE(df.rows() == grid_->size(), "dq: fields do not match the grid");
  const Eigen::VectorXd nda = area_factor_derivative(df);
  Points out(grid_->size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < grid_->size(); ++k)
    out.row(k) = sqrt_area_[k] * df.row(k) + f_.row(k) * (nda[k] / (2.0 * sqrt_area_[k]));
  return out;
}

// beta . da = beta . (dft x fp + ft x dfp) / sin = dft . (fp x beta') + dfp . (beta' x ft), beta' = beta / sin
void QDerivative::through_da(const Points& beta, Points& dt, Points& dp) const {
  const sphere::Grid& g = *grid_;
  Points A(g.size(), 3), B(g.size(), 3);
  // A = w (fp x beta), B = w (beta x ft), ring by ring (area_kernels.h)
#pragma omp parallel for schedule(static)
  for (int i = 0; i < g.n_theta(); ++i) {
    const Eigen::Index k = g.index(i, 0);
    detail::cross_weighted(g.n_phi(), g.weights().data() + k, fp_.data() + 3 * k, ft_.data() + 3 * k,
                           beta.data() + 3 * k, A.data() + 3 * k, B.data() + 3 * k);
  }
  dt = diff_theta_t(g, A);
  dp = diff_phi_t(g, B);
}

Points QDerivative::adjoint(const Points& u) const {
  const sphere::Grid& g = *grid_;
  ATLAS_REQUIRE(u.rows() == g.size(), "dq_adjoint: fields do not match the grid");
  Points beta(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < g.n_theta(); ++i)  // ring by ring: no integer division per node
    for (int k = i * g.n_phi(), end = k + g.n_phi(); k < end; ++k) {
      const double inv_s = 1.0 / g.sin_theta()[i];
      // <u, f (n.da)/(2 sqrt|a|)> = beta . da, beta = (u.f) n / (2 sqrt|a|)
      beta.row(k) = (u.row(k).dot(f_.row(k)) / (2.0 * sqrt_area_[k])) * (Vec3(a_.row(k)) / clamped_[k]) * inv_s;
    }
  Points dt, dp;
  through_da(beta, dt, dp);
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k) {
    const double w = g.weights()[k], inv_w = 1.0 / w;
    for (int c = 0; c < 3; ++c) out(k, c) = (w * sqrt_area_[k] * u(k, c) + dt(k, c) + dp(k, c)) * inv_w;
  }
  return out;
}

Points QDerivative::area_factor_adjoint(const Eigen::VectorXd& rho) const {
  const sphere::Grid& g = *grid_;
  ATLAS_REQUIRE(rho.size() == g.size(), "QDerivative: the scalar field does not match the grid");
  Points beta(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < g.n_theta(); ++i)  // ring by ring: no integer division per node
    for (int k = i * g.n_phi(), end = k + g.n_phi(); k < end; ++k) {
      const double inv_s = 1.0 / g.sin_theta()[i];
      beta.row(k) = rho[k] * (Vec3(a_.row(k)) / clamped_[k]) * inv_s;
    }
  Points dt, dp;
  through_da(beta, dt, dp);
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k) {
    const double inv_w = 1.0 / g.weights()[k];
    for (int c = 0; c < 3; ++c) out(k, c) = (dt(k, c) + dp(k, c)) * inv_w;
  }
  return out;
}

// At a normalised f (sum w |a| = 1, sum w |a| f = 0): N(f + h) = (f + h - c) / sqrt(A), so
//   P h = h - dc[h] - f dA[h] / 2,  dc[h] = sum w (d|a|[h] f + |a| h),  dA[h] = sum w d|a|[h],
// and with dQ[const] = sqrt|a| const (d|a| of a constant is 0) and dQ[f] = 2 Q (|a| is
// quadratic in f): dQ[P h] = dQ[h] - sqrt|a| dc[h] - Q dA[h].
void QDerivative::constraint_variations(const Points& h, Eigen::VectorXd& da, Eigen::RowVector3d& dc, double& dA) const {
  const sphere::Grid& g = *grid_;
  ATLAS_REQUIRE(h.rows() == g.size(), "QDerivative: the field does not match the grid");
  da = area_factor_derivative(h);
  const Eigen::VectorXd& w = g.weights();
  dc = (w.cwiseProduct(da)).transpose() * f_ + (w.cwiseProduct(area_)).transpose() * h;
  dA = w.dot(da);
}

Points QDerivative::normalise_derivative(const Points& h) const {
  Eigen::VectorXd da;
  Eigen::RowVector3d dc;
  double dA = 0;
  constraint_variations(h, da, dc, dA);
  return (h.rowwise() - dc) - f_ * (0.5 * dA);
}

Points QDerivative::apply_normalised(const Points& h) const {
  const sphere::Grid& g = *grid_;
  Eigen::VectorXd da;
  Eigen::RowVector3d dc;
  double dA = 0;
  constraint_variations(h, da, dc, dA);
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k) {
    // dQ[f] / 2 = f (sqrt|a| + |a| / sqrt|a|) / 2 with the clamped root, = sqrt|a| f unclamped
    const double e = 0.5 * (sqrt_area_[k] + area_[k] / sqrt_area_[k]);
    out.row(k) = sqrt_area_[k] * (h.row(k) - dc) + f_.row(k) * (da[k] / (2.0 * sqrt_area_[k]) - e * dA);
  }
  return out;
}

// The adjoint of h -> dQ[P h] = dQ[h] - sqrt|a| dc[h] - Q dA[h]: with ubar = sum w sqrt|a| u and
// m = sum w sqrt|a| u . f (the same clamped roots as apply_normalised; so <u, sqrt|a| dc[h]> = ubar . dc[h] and <u, Q dA[h]> = m dA[h]),
//   = sqrt|a| u - |a| ubar + d|a|^*[ u . f / (2 sqrt|a|) - f . ubar - m ],
// one pass through d|a|^* like adjoint().
Points QDerivative::adjoint_normalised(const Points& u) const {
  const sphere::Grid& g = *grid_;
  ATLAS_REQUIRE(u.rows() == g.size(), "QDerivative: the field does not match the grid");
  const Eigen::VectorXd& w = g.weights();
  Eigen::RowVector3d ubar = Eigen::RowVector3d::Zero();
  double m = 0;
  for (int k = 0; k < g.size(); ++k) {  // serial: the same sums whatever the thread count
    const double e = 0.5 * (sqrt_area_[k] + area_[k] / sqrt_area_[k]);
    ubar += w[k] * sqrt_area_[k] * u.row(k);
    m += w[k] * e * u.row(k).dot(f_.row(k));
  }
  Eigen::VectorXd rho(g.size());
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k)
    rho[k] = u.row(k).dot(f_.row(k)) / (2.0 * sqrt_area_[k]) - f_.row(k).dot(ubar) - m;
  Points out = area_factor_adjoint(rho);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k) out.row(k) += sqrt_area_[k] * u.row(k) - area_[k] * ubar;
  return out;
}

Points dq(const sphere::Grid& g, const Points& f, const Points& df) {
  ATLAS_REQUIRE(f.rows() == g.size() && df.rows() == g.size(), "dq: fields do not match the grid");
  return QDerivative(g, f).apply(df);
}

Points dq_adjoint(const sphere::Grid& g, const Points& f, const Points& u) {
  ATLAS_REQUIRE(f.rows() == g.size() && u.rows() == g.size(), "dq_adjoint: fields do not match the grid");
  return QDerivative(g, f).adjoint(u);
}

}  // namespace atlas::qmap

#include "atlas/shape_space/exp_map.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "atlas/core/allocator.h"
#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/shape_space/tangent_space.h"
#include "atlas/sphere/grid_ops.h"
#include "field_space.h"

namespace atlas::shape_space {

const char* to_string(ExpStatus s) {
  switch (s) {
    case ExpStatus::Converged: return "converged";
    case ExpStatus::Degenerate: return "degenerate";
    default: return "not_converged";
  }
}

ExpOptions ExpOptions::matching(const geodesic::PathOptions& path) {
  ATLAS_REQUIRE(!path.levels.empty(), "ExpOptions::matching: no levels");
  ExpOptions o;
  o.steps = path.levels.back().steps;
  o.degree = path.levels.back().degree;
  o.pre_shape = path.pre_shape;
  return o;
}

namespace {

// A Newton solve that ends with its last update above this fraction of the segment failed (a near
// miss of newton_tolerance is common and later shots recover from it; such a failure is not)
constexpr double kFailedSolve = 1e-3;

struct Shot {
  std::vector<Points> F, Q;
  std::vector<Eigen::VectorXd> corrections;  // per step k = 1..T-1 (index k), the converged coefficients
  double length = 0, energy = 0, max_residual = 0;
  int newton = 0, cg = 0;
  bool converged = true, degenerate = false;
  bool failed_step = false;  // stopped at a step whose Newton solve failed (ExpOptions::stop_on_failed_step)
};

// normalise(G) with its scale sqrt(A(G)); false when G has no area (a collapsed surface)
bool normalise_scaled(const sphere::Grid& g, const Points& G, Points& F, double& scale) {
  const double A = qmap::surface_area(g, G);
  if (!(A > 0) || !std::isfinite(A)) return false;
  scale = std::sqrt(A);
  F = (G.rowwise() - qmap::centroid(g, G).transpose()) / scale;
  return F.allFinite();
}

class Shooter {
 public:
  Shooter(const PreShape& mu, const Points& v, const ExpOptions& o, const Points& extra)
      : g_(mu.grid()), mu_(mu), v_(v), o_(o), H_(g_, o.degree, extra.rows() ? std::vector<Points>{extra} : std::vector<Points>{}) {
    const qmap::QDerivative D(g_, mu.surface());
    K_ = H_.metric_gram(D, o.pre_shape);
    if (o.pre_shape) {
      // the translations (degree 0) do not move N(G): pinned to 0 (identity rows of the system)
      const double unit = K_.diagonal().mean();
      for (int d = 0; d < 3; ++d) {
        const int i = d * H_.harmonics();
        K_.row(i).setZero();
        K_.col(i).setZero();
        K_(i, i) = unit;
      }
      pinned_unit_ = unit;
    }
    const double ridge = 1e-12 * K_.diagonal().mean();
    K_.diagonal().array() += ridge;
    precond_.compute(K_);
    if (precond_.info() != Eigen::Success) throw NumericalError("exp_map: the metric is degenerate at mu");
  }

  // one shot with first step mu + lambda v / T; `warm` holds the previous shot's corrections
  // (scaled by (lambda / warm_lambda)^2: they grow like the path's curvature term)
  Shot shoot(double lambda, const Shot* warm, double warm_lambda) const {
    const int T = o_.steps;
    Shot s;
    s.F.resize(T + 1);
    s.Q.resize(T + 1);
    s.corrections.assign(T, Eigen::VectorXd::Zero(H_.size()));
    s.F[0] = mu_.surface();
    s.Q[0] = mu_.q();
    s.F[1] = mu_.surface() + (lambda / T) * v_;
    double scale = 1;
    if (o_.pre_shape && !normalise_scaled(g_, Points(s.F[1]), s.F[1], scale)) {
      s.degenerate = true;
      return s;
    }
    s.Q[1] = qmap::q_map(g_, s.F[1]);
    Eigen::VectorXd c = Eigen::VectorXd::Zero(H_.size());
    for (int k = 1; k < T; ++k) {
      if (warm) c = warm->corrections[k] * std::pow(lambda / warm_lambda, 2);
      const Points Fhat = 2.0 * s.F[k] - s.F[k - 1];
      const Points qhat = 2.0 * s.Q[k] - s.Q[k - 1];
      const double seg = sphere::norm(g_, s.Q[k] - s.Q[k - 1]);
      const qmap::QDerivative Dk(g_, s.F[k]);
      bool step_ok = false;
      double move = std::numeric_limits<double>::infinity();
      // Newton on R(c) = B^T dQ_{F_k}^* (Q(Fhat + B c) - qhat) = 0, with its exact Jacobian
      // B^T dQ_{F_k}^* dQ_F B (GMRES), damped on the merit R^T K^-1 R (K: the metric at mu).
      // In the pre-shape space F = N(Fhat + B c) and both dQ's go through the normalisation
      // (qmap::QDerivative::apply_normalised / adjoint_normalised; the scale s of Fhat + B c divides).
      Points F;
      if (!next_surface(Fhat, c, F, scale)) {
        s.degenerate = true;
        break;
      }
      Points Q = qmap::q_map(g_, F);
      Eigen::VectorXd R = residual(Dk, Q - qhat);
      double merit = R.dot(precond_.solve(R));
      // inexact Newton: the forcing term follows the residual's decrease (Eisenstat-Walker, choice 2)
      double eta = 1e-2, merit_prev = merit;
      for (int it = 0; it < o_.max_newton && !s.degenerate; ++it) {
        const qmap::QDerivative DF(g_, F);
        const Eigen::VectorXd delta = gmres(Dk, DF, scale, -R, eta, s.cg);
        ++s.newton;
        move = std::sqrt(std::max(0.0, delta.dot(K_ * delta)));  // ||dQ_mu B delta||
        double t = 1.0;
        bool accepted = false;
        for (int bt = 0; bt < 12; ++bt, t *= 0.5) {
          const Eigen::VectorXd cn = c + t * delta;
          Points Fn;
          double sn = 1;
          if (!next_surface(Fhat, cn, Fn, sn)) continue;
          Points Qn = qmap::q_map(g_, Fn);
          if (!Qn.allFinite()) continue;
          Eigen::VectorXd Rn = residual(Dk, Qn - qhat);
          const double mn = Rn.dot(precond_.solve(Rn));
          if (mn <= (1 - 1e-4 * t) * merit || move <= o_.newton_tolerance * seg) {
            c = cn;
            scale = sn;
            F = std::move(Fn);
            Q = std::move(Qn);
            R = std::move(Rn);
            merit = mn;
            accepted = true;
            break;
          }
        }
        if (!accepted) {
          if (!(merit > 0) || !std::isfinite(merit)) s.degenerate = true;
          break;
        }
        move *= t;
        eta = std::clamp(0.9 * merit / merit_prev, 1e-10, 1e-2);  // merit is a squared residual
        merit_prev = merit;
        if (move <= o_.newton_tolerance * seg) {
          step_ok = true;
          break;
        }
      }
      if (s.degenerate) break;
      s.max_residual = std::max(s.max_residual, seg > 0 ? move / seg : 0.0);
      if (!step_ok) s.converged = false;
      if (!step_ok && o_.stop_on_failed_step && move > kFailedSolve * seg) {
        s.failed_step = true;
        break;
      }
      s.corrections[k] = c;
      s.F[k + 1] = F;
      s.Q[k + 1] = qmap::q_map(g_, s.F[k + 1]);
      if (!s.Q[k + 1].allFinite()) {
        s.degenerate = true;
        break;
      }
    }
    if (s.degenerate || s.failed_step) return s;
    for (int k = 0; k < T; ++k) {
      const double d2 = sphere::inner(g_, s.Q[k + 1] - s.Q[k], s.Q[k + 1] - s.Q[k]);
      s.length += std::sqrt(d2);
      s.energy += T * d2;
    }
    return s;
  }

 private:
  // F_{k+1} = Fhat + B c, or N(Fhat + B c) with the scale of Fhat + B c in the pre-shape space
  bool next_surface(const Points& Fhat, const Eigen::VectorXd& c, Points& F, double& scale) const {
    F = Fhat + H_.synthesise(unpinned(c));
    scale = 1;
    if (!o_.pre_shape) return F.allFinite();
    return normalise_scaled(g_, Points(F), F, scale);
  }
  // B^T dQ_{F_k}^* u (through the normalisation in the pre-shape space); pinned entries 0
  Eigen::VectorXd residual(const qmap::QDerivative& Dk, const Points& u) const {
    Eigen::VectorXd r = H_.analyse(o_.pre_shape ? Dk.adjoint_normalised(u) : Dk.adjoint(u));
    return unpinned(r);
  }
  // x with the pinned (translation) entries set to 0
  Eigen::VectorXd unpinned(const Eigen::VectorXd& x) const {
    if (!o_.pre_shape) return x;
    Eigen::VectorXd y = x;
    for (int d = 0; d < 3; ++d) y[d * H_.harmonics()] = 0;
    return y;
  }

  // (B^T dQ_{F_k}^* dQ_F B) x = b by restarted GMRES, right-preconditioned with K^-1 (K: the
  // same matrix at mu, factorised once), to the relative residual `tol`
  Eigen::VectorXd gmres(const qmap::QDerivative& Dk, const qmap::QDerivative& DF, double scale, const Eigen::VectorXd& b,
                        double tol, int& iterations) const {
    auto A = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      if (!o_.pre_shape) return H_.analyse(Dk.adjoint(DF.apply(H_.synthesise(x))));
      Eigen::VectorXd y = residual(Dk, DF.apply_normalised(H_.synthesise(unpinned(x))) / scale);
      for (int d = 0; d < 3; ++d) y[d * H_.harmonics()] = pinned_unit_ * x[d * H_.harmonics()];
      return y;
    };
    const int n = static_cast<int>(b.size()), m = 40;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    const double bn = b.norm();
    if (bn == 0) return x;
    int total = 0;
    while (total < o_.max_cg) {
      const Eigen::VectorXd r0 = b - A(x);
      const double beta = r0.norm();
      if (beta <= tol * bn) break;
      Eigen::MatrixXd V(n, m + 1), Hh = Eigen::MatrixXd::Zero(m + 1, m);
      Eigen::VectorXd cs(m), sn(m), e = Eigen::VectorXd::Zero(m + 1);
      V.col(0) = r0 / beta;
      e[0] = beta;
      int j = 0;
      for (; j < m && total < o_.max_cg; ++j) {
        Eigen::VectorXd w = A(precond_.solve(V.col(j)));
        ++total;
        for (int i = 0; i <= j; ++i) {
          Hh(i, j) = w.dot(V.col(i));
          w -= Hh(i, j) * V.col(i);
        }
        Hh(j + 1, j) = w.norm();
        const bool breakdown = !(Hh(j + 1, j) > 1e-300);
        if (!breakdown) V.col(j + 1) = w / Hh(j + 1, j);
        for (int i = 0; i < j; ++i) {  // earlier rotations
          const double h0 = cs[i] * Hh(i, j) + sn[i] * Hh(i + 1, j);
          Hh(i + 1, j) = -sn[i] * Hh(i, j) + cs[i] * Hh(i + 1, j);
          Hh(i, j) = h0;
        }
        const double rr = std::hypot(Hh(j, j), Hh(j + 1, j));
        cs[j] = rr > 0 ? Hh(j, j) / rr : 1;
        sn[j] = rr > 0 ? Hh(j + 1, j) / rr : 0;
        Hh(j, j) = rr;
        Hh(j + 1, j) = 0;
        e[j + 1] = -sn[j] * e[j];
        e[j] = cs[j] * e[j];
        if (std::abs(e[j + 1]) <= tol * bn || breakdown) {
          ++j;
          break;
        }
      }
      // solve the upper triangular system and update
      Eigen::VectorXd y = Hh.topLeftCorner(j, j).triangularView<Eigen::Upper>().solve(e.head(j));
      x += precond_.solve(V.leftCols(j) * y);
      if (std::abs(e[j]) <= tol * bn) break;
    }
    iterations += total;
    return x;
  }

  const sphere::Grid& g_;
  const PreShape& mu_;
  const Points& v_;
  const ExpOptions& o_;
  detail::FieldSpace H_;
  Eigen::MatrixXd K_;
  double pinned_unit_ = 1;
  Eigen::LLT<Eigen::MatrixXd> precond_;
};

double min_area_factor(const sphere::Grid& g, const Points& F) {
  const Eigen::VectorXd af = qmap::area_factor(g, F);
  return af.minCoeff() * 4 * std::numbers::pi / sphere::integrate(g, af);
}

}  // namespace

ExpResult exp_map(const PreShape& mu, const Points& v, const ExpOptions& o) {
  using clock = std::chrono::steady_clock;
  tune_allocator();
  const ThreadBudget budget;
  const auto t0 = clock::now();
  const sphere::Grid& g = mu.grid();
  ATLAS_REQUIRE(v.rows() == g.size(), "exp_map: the tangent vector does not match the grid");
  if (!v.allFinite()) throw NumericalError("exp_map: the tangent vector has non-finite values");
  ATLAS_REQUIRE(o.steps >= 1 && o.steps <= 256, "exp_map: steps must be in [1, 256]");
  ATLAS_REQUIRE(o.degree >= 0 && o.degree <= 30, "exp_map: degree must be in [0, 30]");
  ATLAS_REQUIRE(o.max_newton >= 1 && o.max_cg >= 1 && o.max_shots >= 1, "exp_map: iteration limits must be >= 1");
  ExpResult res;
  const double target = norm(mu, v);
  if (target == 0) {
    res.f = mu.surface();
    res.path.assign(o.steps + 1, mu.surface());
    res.min_area_factor = min_area_factor(g, mu.surface());
    return res;
  }
  // the correction space: harmonics and v; v enters through its part outside the harmonics (the
  // same span, better conditioned), and not at all when it is a harmonic field itself
  const detail::FieldSpace harmonics(g, o.degree, {});
  Eigen::VectorXd hv = harmonics.analyse(v);
  Points extra = v - harmonics.synthesise(hv);
  if (sphere::norm(g, extra) <= 1e-6 * sphere::norm(g, v)) extra.resize(0, 3);
  const Shooter shooter(mu, v, o, extra);

  // secant iteration on lambda: length(lambda) = ||v||_mu
  double lam_prev = 0, len_prev = 0, lam = 1.0;
  Shot best, prev;
  bool have_prev = false;
  bool previous_failed = false;
  for (int shot = 0; shot < o.max_shots; ++shot) {
    Shot s = shooter.shoot(lam, have_prev ? &prev : nullptr, lam_prev);
    ++res.shots;
    res.newton_iterations += s.newton;
    res.cg_iterations += s.cg;
    if (s.degenerate || s.failed_step) {
      res.status = s.degenerate ? ExpStatus::Degenerate : ExpStatus::NotConverged;
      best = std::move(s);
      break;
    }
    const double err = std::abs(s.length - target);
    const bool done = err <= o.length_tolerance * target;
    const double next = !have_prev ? lam * target / s.length
                                   : lam + (target - s.length) * (lam - lam_prev) / (s.length - len_prev);
    lam_prev = lam;
    len_prev = s.length;
    res.lambda = lam;
    prev = s;
    have_prev = true;
    best = std::move(s);
    if (done) break;
    // two shots in a row with a step whose Newton solve failed badly (its last update above kFailedSolve
    // of the segment; a near miss at the 1e-9 tolerance is common and later shots recover): they
    // do not (measured on a Karcher step of TOSCA cats: residual 2.8, 74 s spent before giving up)
    const bool bad = !best.converged && best.max_residual > kFailedSolve;
    const bool failing = bad && previous_failed;
    previous_failed = bad;
    if (shot + 1 == o.max_shots || !std::isfinite(next) || next <= 0 || failing) {
      res.status = ExpStatus::NotConverged;
      break;
    }
    lam = next;
  }
  if (res.status == ExpStatus::Converged && !best.converged) res.status = ExpStatus::NotConverged;
  if (res.status != ExpStatus::Degenerate && !best.failed_step) {
    res.length = best.length;
    res.energy = best.energy;
    res.max_residual = best.max_residual;
    res.min_area_factor = std::numeric_limits<double>::infinity();
    for (const Points& F : best.F) res.min_area_factor = std::min(res.min_area_factor, min_area_factor(g, F));
    res.f = best.F.back();
    res.path = std::move(best.F);
  } else {
    // the last surface reached before the collapse (or the failed step)
    for (const Points& F : best.F)
      if (F.size() && F.allFinite()) {
        res.f = F;
        res.path.push_back(F);
      }
    res.min_area_factor = best.failed_step ? min_area_factor(g, res.f) : 0;
    if (best.failed_step) res.max_residual = best.max_residual;
  }
  res.seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return res;
}

}  // namespace atlas::shape_space

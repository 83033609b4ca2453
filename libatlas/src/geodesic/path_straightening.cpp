#include "atlas/geodesic/path_straightening.h"

#include <LBFGS.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "atlas/basis/real_sh.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/basis/tangent_transform.h"
#include "atlas/core/allocator.h"
#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::geodesic {

const char* to_string(PathStatus s) {
  switch (s) {
    case PathStatus::Converged: return "converged";
    case PathStatus::LineSearchStopped: return "line_search_stopped";
    default: return "max_iterations";
  }
}

void path_energy(const sphere::Grid& g, const std::vector<Points>& path, double& energy, double& length) {
  ATLAS_REQUIRE(path.size() >= 2, "path_energy: a path needs at least 2 surfaces");
  const int T = static_cast<int>(path.size()) - 1;
  std::vector<Points> Q(path.size());
  for (size_t k = 0; k < path.size(); ++k) Q[k] = qmap::q_map(g, path[k]);
  energy = length = 0;
  for (int k = 0; k < T; ++k) {
    const Points d = Q[k + 1] - Q[k];
    const double d2 = sphere::inner(g, d, d);
    energy += T * d2;
    length += std::sqrt(d2);
  }
}

namespace {

// The path objective over the harmonic offsets of the interior surfaces.
struct PathProblem {
  const sphere::Grid& g;
  const Points& f1;
  const Points& f2;
  int T, nY, L;
  basis::TangentTransform tr;
  Points q1, q2, d12;  // d12 = f2 - f1
  double best_f = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x;
  int evaluations = 0;

  PathProblem(const sphere::Grid& grid, const Points& a, const Points& b, int steps, int L)
      : g(grid), f1(a), f2(b), T(steps), nY(basis::sh_count(L)), L(L), tr(grid, std::max(L, 1)) {
    q1 = qmap::q_map(g, f1);
    q2 = qmap::q_map(g, f2);
    d12 = f2 - f1;
  }
  int size() const { return (T - 1) * (3 * nY + 1); }
  // x: (T-1) blocks of nY x 3 coefficients (column-major within a block: coordinate outer),
  // then the T-1 times tau_k of the linear part (initially k / T)
  double tau(const Eigen::VectorXd& x, int k) const { return x[(T - 1) * 3 * nY + (k - 1)]; }
  Points surface(const Eigen::VectorXd& x, int k) const {
    if (k == 0) return f1;
    if (k == T) return f2;
    const Eigen::Map<const Eigen::MatrixXd> C(x.data() + (k - 1) * 3 * nY, nY, 3);
    Points F = f1 + tau(x, k) * d12;
    F += tr.synthesise_scalar(C, L);
    return F;
  }

  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    ++evaluations;
    std::vector<Points> F(T + 1), Q(T + 1);
#pragma omp parallel for schedule(static)
    for (int k = 0; k <= T; ++k) {
      F[k] = surface(x, k);
      Q[k] = k == 0 ? q1 : (k == T ? q2 : qmap::q_map(g, F[k]));
    }
    std::vector<double> d2(T);
    std::vector<Points> D(T);
    for (int k = 0; k < T; ++k) {
      D[k] = Q[k + 1] - Q[k];
      d2[k] = sphere::inner(g, D[k], D[k]);
    }
    double E = 0;
    for (int k = 0; k < T; ++k) E += T * d2[k];
    grad.resize(x.size());
#pragma omp parallel for schedule(static)
    for (int k = 1; k < T; ++k) {
      // dE/dF_k (weighted) = 2T dQ*_{F_k}[D_{k-1} - D_k]
      const Points u = D[k - 1] - D[k];
      const Points gk = qmap::dq_adjoint(g, F[k], u) * (2.0 * T);
      Eigen::Map<Eigen::MatrixXd> G(grad.data() + (k - 1) * 3 * nY, nY, 3);
      G = tr.analyse_scalar(Eigen::MatrixXd(gk), L);
      grad[(T - 1) * 3 * nY + (k - 1)] = sphere::inner(g, gk, d12);
    }
    if (std::isfinite(E) && E < best_f) {
      best_f = E;
      best_x = x;
    }
    return E;
  }
};

double min_area_factor(const sphere::Grid& g, const Points& F, double& area) {
  const Eigen::VectorXd af = qmap::area_factor(g, F);
  area = sphere::integrate(g, af);
  return af.minCoeff() * 4 * std::numbers::pi / area;
}

// Offsets of one level carried to a finer (T, L): piecewise-linear in t, zero-padded in degree;
// the times tau likewise (tau = t at the ends).
Eigen::VectorXd refine(const Eigen::VectorXd& x, int T0, int n0, int T1, int n1) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero((T1 - 1) * (3 * n1 + 1));
  for (int k = 1; k < T1; ++k) out[(T1 - 1) * 3 * n1 + k - 1] = double(k) / T1;
  if (x.size() == 0) return out;
  auto coarse_tau = [&](int k) { return k <= 0 ? 0.0 : (k >= T0 ? 1.0 : x[(T0 - 1) * 3 * n0 + k - 1]); };
  for (int k = 1; k < T1; ++k) {
    const double t = double(k) / T1 * T0;
    const int k0 = static_cast<int>(std::floor(t));
    const double a = t - k0;
    out[(T1 - 1) * 3 * n1 + k - 1] = (1 - a) * coarse_tau(k0) + a * coarse_tau(k0 + 1);
  }
  auto coarse = [&](int k) -> Eigen::MatrixXd {
    if (k <= 0 || k >= T0) return Eigen::MatrixXd::Zero(n0, 3);
    return Eigen::Map<const Eigen::MatrixXd>(x.data() + (k - 1) * 3 * n0, n0, 3);
  };
  for (int k = 1; k < T1; ++k) {
    const double t = double(k) / T1 * T0;
    const int k0 = static_cast<int>(std::floor(t));
    const double a = t - k0;
    const Eigen::MatrixXd c = (1 - a) * coarse(k0) + a * coarse(k0 + 1);
    Eigen::Map<Eigen::MatrixXd> C(out.data() + (k - 1) * 3 * n1, n1, 3);
    C.topRows(std::min(n0, n1)) = c.topRows(std::min(n0, n1));
  }
  return out;
}

}  // namespace

namespace {
// Runs the levels; returns the offsets and the last level's problem data through `last`.
struct LevelRun {
  Eigen::VectorXd x;
  int iterations = 0;
  PathStatus status = PathStatus::Converged;
  double last_length = 0;
  std::vector<Points> last_path;
};

LevelRun run_levels(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, bool keep_path);
}  // namespace

double straighten_length(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o) {
  ATLAS_REQUIRE(!o.levels.empty(), "straighten_length: no levels");
  const ThreadBudget budget;
  return run_levels(g, f1, f2, o, false).last_length;
}

PathResult straighten(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o) {
  using clock = std::chrono::steady_clock;
  tune_allocator();
  const ThreadBudget budget;
  const auto t0 = clock::now();
  ATLAS_REQUIRE(f1.rows() == g.size() && f2.rows() == g.size(), "straighten: surfaces do not match the grid");
  if (!f1.allFinite() || !f2.allFinite()) throw NumericalError("straighten: non-finite surface values");
  ATLAS_REQUIRE(!o.levels.empty(), "straighten: no levels");
  for (const auto& lv : o.levels)
    ATLAS_REQUIRE(lv.steps >= 1 && lv.degree >= 0 && lv.degree <= 30 && lv.coarse >= 1,
                  "straighten: levels need T >= 1, 0 <= degree <= 30, coarse >= 1");
  ATLAS_REQUIRE(o.levels.back().coarse == 1, "straighten: the last level must use the full grid");
  PathResult res;
  LevelRun run = run_levels(g, f1, f2, o, true);
  res.path = std::move(run.last_path);
  res.iterations = run.iterations;
  const PathStatus status = run.status;
  res.status = status;
  const int T = static_cast<int>(res.path.size()) - 1;
  path_energy(g, res.path, res.energy, res.length);
  std::vector<Points> lin(T + 1);
  for (int k = 0; k <= T; ++k) lin[k] = (1 - double(k) / T) * f1 + (double(k) / T) * f2;
  path_energy(g, lin, res.linear_energy, res.linear_length);
  const Points dq = qmap::q_map(g, f2) - qmap::q_map(g, f1);
  res.chord = sphere::norm(g, dq);
  res.min_area_factor = res.linear_min_area_factor = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= T; ++k) {
    double a = 0, al = 0;
    res.min_area_factor = std::min(res.min_area_factor, min_area_factor(g, res.path[k], a));
    res.linear_min_area_factor = std::min(res.linear_min_area_factor, min_area_factor(g, lin[k], al));
    res.areas.push_back(a);
    res.linear_areas.push_back(al);
  }
  // shooting vectors: the initial velocities at both ends, scaled to metric norm = length
  auto shoot = [&](const Points& at, const Points& next) {
    Points v = T * (next - at);
    const double n = sphere::norm(g, qmap::dq(g, at, v));
    return n > 0 ? Points(v * (res.length / n)) : v;
  };
  res.shoot_a = shoot(res.path[0], res.path[1]);
  res.shoot_b = shoot(res.path[T], res.path[T - 1]);
  res.seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return res;
}

namespace {
// The problem L-BFGS sees: the offsets in scaled coordinates y = sqrt(d) x, d_j an estimate of
// the curvature of E along variable j, and E divided by its value at the level's start, so that
// the optimiser's tolerances are relative (LBFGS++ compares changes of E with max(1, |E|)).
struct ScaledProblem {
  PathProblem& P;
  Eigen::VectorXd inv_sqrt_d;  // 1 / sqrt(d_j)
  double inv_e0 = 1;
  double operator()(const Eigen::VectorXd& y, Eigen::VectorXd& gy) {
    Eigen::VectorXd gx;
    const double e = P(y.cwiseProduct(inv_sqrt_d), gx);
    gy = gx.cwiseProduct(inv_sqrt_d) * inv_e0;
    return e * inv_e0;
  }
};

// d for the harmonic coefficients of degree <= L (nY x 3 per interior surface, then the times):
// ||dQ[Y_lm e_c]||^2 at the middle of the linear path, and ||dQ[f2 - f1]||^2 for the times,
// computed once on the first level's grid (the offsets are harmonic coefficients, so the same
// numbers serve every grid). L-BFGS is invariant to a common factor; only the ratios matter.
struct Curvature {
  int L = -1;
  Eigen::VectorXd coeff;  // 3 nY(L): block c holds ||dQ[Y_j e_c]||^2
  double tau = 1;
};
Curvature curvature(const sphere::Grid& g, const Points& f1, const Points& f2, int L) {
  Curvature c;
  c.L = L;
  const int nY = basis::sh_count(L);
  const qmap::QDerivative D(g, 0.5 * (f1 + f2));
  const Eigen::MatrixXd Y = basis::sh_values(L, g.points());
  c.coeff.resize(3 * nY);
  for (int d = 0; d < 3; ++d)
    for (int j = 0; j < nY; ++j) {
      Points col = Points::Zero(g.size(), 3);
      col.col(d) = Y.col(j);
      const Points p = D.apply(col);
      c.coeff[d * nY + j] = sphere::inner(g, p, p);
    }
  const Points pd = D.apply(f2 - f1);
  c.tau = sphere::inner(g, pd, pd);
  const double floor = 1e-12 * std::max(c.coeff.maxCoeff(), c.tau);
  c.coeff = c.coeff.cwiseMax(floor);
  c.tau = std::max(c.tau, floor);
  return c;
}
Eigen::VectorXd inv_sqrt_scales(const Curvature& c, int T, int L) {
  const int nY = basis::sh_count(L), nY0 = basis::sh_count(c.L);
  Eigen::VectorXd d((T - 1) * (3 * nY + 1));
  for (int k = 1; k < T; ++k) {
    for (int dim = 0; dim < 3; ++dim)
      for (int j = 0; j < nY; ++j) d[(k - 1) * 3 * nY + dim * nY + j] = c.coeff[dim * nY0 + j];
    d[(T - 1) * 3 * nY + k - 1] = c.tau;
  }
  return d.cwiseSqrt().cwiseInverse();
}

LevelRun run_levels(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, bool keep_path) {
  LevelRun out;
  Eigen::VectorXd x;
  int T_prev = 0, n_prev = 0;
  PathStatus status = PathStatus::Converged;
  int max_degree = 0;
  for (const auto& lv : o.levels) max_degree = std::max(max_degree, lv.degree);
  Curvature curv;
  for (size_t li = 0; li < o.levels.size(); ++li) {
    const int T = o.levels[li].steps, L = o.levels[li].degree;
    const sphere::Grid lg = sphere::coarse_grid(g, o.levels[li].coarse);
    const Points a = sphere::restrict_nested(g, lg, f1), b = sphere::restrict_nested(g, lg, f2);
    PathProblem P(lg, a, b, T, L);
    x = refine(x, T_prev, n_prev, T, P.nY);
    if (T > 1) {
      LBFGSpp::LBFGSParam<double> param;
      param.m = 8;
      param.epsilon = 1e-10;
      param.epsilon_rel = 1e-10;
      param.past = 5;
      param.delta = o.rel_tol;
      param.max_iterations = o.levels[li].max_iterations;
      param.max_linesearch = 40;
      param.linesearch = LBFGSpp::LBFGS_LINESEARCH_BACKTRACKING_STRONG_WOLFE;
      LBFGSpp::LBFGSSolver<double, LBFGSpp::LineSearchNocedalWright> solver(param);
      double fx = 0;
      if (curv.L < 0) curv = curvature(lg, a, b, max_degree);
      ScaledProblem S{P, inv_sqrt_scales(curv, T, L)};
      Eigen::VectorXd g0;
      const double e0 = P(x, g0);
      // a path whose energy is at round-off level (two copies of one surface) is straight already
      const double floor = 1e-20 * std::max(sphere::inner(lg, P.q1, P.q1), sphere::inner(lg, P.q2, P.q2));
      const bool at_floor = !(e0 > floor);
      S.inv_e0 = !at_floor && std::isfinite(e0) ? 1.0 / e0 : 1.0;
      Eigen::VectorXd y = x.cwiseQuotient(S.inv_sqrt_d);
      if (at_floor) {
        status = PathStatus::Converged;
      } else {
        try {
          const int it = solver.minimize(S, y, fx);
          out.iterations += it;
          status = it >= o.levels[li].max_iterations ? PathStatus::MaxIterations : PathStatus::Converged;
        } catch (const std::exception& e) {
          if (std::getenv("ATLAS_DEBUG_PATH")) fprintf(stderr, "line search: %s\n", e.what());
          // the line search could not improve further (at round-off level): keep the best point
          status = PathStatus::LineSearchStopped;
        }
      }
      x = P.best_x.size() == x.size() ? P.best_x : Eigen::VectorXd(y.cwiseProduct(S.inv_sqrt_d));
    }
    T_prev = T;
    n_prev = P.nY;
    if (li + 1 == o.levels.size()) {
      std::vector<Points> path(T + 1);
      for (int k = 0; k <= T; ++k) path[k] = P.surface(x, k);
      double e = 0;
      path_energy(lg, path, e, out.last_length);
      if (keep_path) out.last_path = std::move(path);
    }
  }
  out.x = x;
  out.status = status;
  return out;
}
}  // namespace

}  // namespace atlas::geodesic

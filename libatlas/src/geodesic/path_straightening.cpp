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

namespace detail {
// The curvature scales of the offsets (ScaledProblem below), computed once per straightening.
struct Curvature {
  int L = -1;
  Eigen::VectorXd coeff;  // 3 nY(L): block c holds ||dQ[Y_j e_c]||^2
  double tau = 1;
  double alpha = 1;  // ||dQ[the detail of the mid surface beyond degree L]||^2
};
}  // namespace detail

// What one level hands to the next: the offsets, their T and harmonic count, the curvature
// scales (computed once, on the first level's grid), the iterations so far and the status.
struct PartialPath::State {
  size_t next = 0;  // the first level still to run
  Eigen::VectorXd x;
  int T_prev = 0, n_prev = 0;
  detail::Curvature curv;
  int iterations = 0;
  PathStatus status = PathStatus::Converged;
  double last_length = 0;
  std::vector<Points> last_path;
  double end_gamma = 0;           // 1 / the curvature the last run ended with (0: none yet) ...
  int gamma_T = 0, gamma_nY = 0;  // ... and the T and harmonic count of the level it ran on
  int last_level_iterations = 0;  // taken in the last level so far (advance_partial)
  bool last_level_done = false;   // the last level is finished (converged, its cap used, at the
                                  // energy floor or stopped by the line search) in advance_partial
};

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
  bool pre_shape;
  basis::TangentTransform tr;
  Points q1, q2, d12;  // d12 = f2 - f1
  Points nh1, nh12;    // the parts of f1 and d12 beyond degree L (pre-shape space only)
  double best_f = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x;
  int evaluations = 0;

  PathProblem(const sphere::Grid& grid, const Points& a, const Points& b, int steps, int L, bool pre)
      : g(grid), f1(a), f2(b), T(steps), nY(basis::sh_count(L)), L(L), pre_shape(pre), tr(grid, std::max(L, 1)) {
    q1 = qmap::q_map(g, f1);
    q2 = qmap::q_map(g, f2);
    d12 = f2 - f1;
    if (pre_shape) {
      nh1 = f1 - tr.synthesise_scalar(tr.analyse_scalar(Eigen::MatrixXd(f1), L), L);
      nh12 = d12 - tr.synthesise_scalar(tr.analyse_scalar(Eigen::MatrixXd(d12), L), L);
    }
  }
  static int size_for(int T, int nY, bool pre) { return (T - 1) * (3 * nY + 1 + (pre ? 1 : 0)); }
  int size() const { return size_for(T, nY, pre_shape); }
  // x: (T-1) blocks of nY x 3 coefficients (column-major within a block: coordinate outer),
  // then the T-1 times tau_k of the linear part (initially k / T), then in the pre-shape space
  // the T-1 amplitudes alpha_k of the detail beyond degree L (initially 1)
  double tau(const Eigen::VectorXd& x, int k) const { return x[(T - 1) * 3 * nY + (k - 1)]; }
  double alpha(const Eigen::VectorXd& x, int k) const { return pre_shape ? x[(T - 1) * (3 * nY + 1) + (k - 1)] : 1.0; }
  // the raw interior surface G_k: the linear part plus offsets, in the pre-shape space plus
  // (alpha_k - 1) (nh1 + tau_k nh12). normalise(G_k) does not see the scale of G_k, so alpha_k
  // adds no surface to the family; it lets the ratio of the detail to the rest (which the scale
  // sets after normalising) change along one well-scaled variable instead of along a combination
  // of all the harmonics (measured: the L-BFGS iterations to converge fall ~2x)
  Points raw(const Eigen::VectorXd& x, int k) const {
    if (k == 0) return f1;
    if (k == T) return f2;
    const Eigen::Map<const Eigen::MatrixXd> C(x.data() + (k - 1) * 3 * nY, nY, 3);
    const double t = tau(x, k);
    Points F = f1 + t * d12;
    F += tr.synthesise_scalar(C, L);
    if (pre_shape) F += (alpha(x, k) - 1.0) * (nh1 + t * nh12);
    return F;
  }
  // F_k: G_k, or in the pre-shape space N(G_k) = (G_k - c(G_k)) / s_k, s_k = sqrt(A(G_k))
  // (qmap::normalise, without its throw: a collapsed trial surface keeps s = 1)
  // With `q`, also Q(F_k) (for 0 < k < T). In the pre-shape space the area factor of G_k gives the
  // area, the centroid and, divided by A, the area factor of F_k (differences do not see the
  // centroid and scale as 1 / s): one area pass per surface instead of three.
  Points surface(const Eigen::VectorXd& x, int k, double* scale = nullptr, Points* q = nullptr) const {
    Points G = raw(x, k);
    double s = 1;
    if (pre_shape && k > 0 && k < T) {
      Eigen::VectorXd af = qmap::area_factor(g, G);
      const double A = sphere::integrate(g, af);
      if (A > 0 && std::isfinite(A)) {
        const Vec3 c = qmap::centroid(g, G, af);
        s = std::sqrt(A);
        G = (G.rowwise() - c.transpose()) / s;
        af /= A;
      }
      if (q) *q = G.array().colwise() * af.array().sqrt();
    } else if (q) {
      *q = qmap::q_map(g, G);
    }
    if (scale) *scale = s;
    return G;
  }

  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    ++evaluations;
    std::vector<Points> F(T + 1), Q(T + 1);
    std::vector<double> scale(T + 1, 1.0);
#pragma omp parallel for schedule(static)
    for (int k = 0; k <= T; ++k) {
      if (k == 0 || k == T) {
        F[k] = k == 0 ? f1 : f2;
        Q[k] = k == 0 ? q1 : q2;
      } else {
        F[k] = surface(x, k, &scale[k], &Q[k]);
      }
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
      // through the normalisation: d(Q o N)_G = d(Q o N)_F / s at F = N(G) (qmap/q_derivative.h)
      const qmap::QDerivative Dk(g, F[k]);
      const Points gk = pre_shape ? Points(Dk.adjoint_normalised(u) * (2.0 * T / scale[k])) : Points(Dk.adjoint(u) * (2.0 * T));
      Eigen::Map<Eigen::MatrixXd> G(grad.data() + (k - 1) * 3 * nY, nY, 3);
      G = tr.analyse_scalar(Eigen::MatrixXd(gk), L);
      grad[(T - 1) * 3 * nY + (k - 1)] = sphere::inner(g, gk, d12);
      if (pre_shape) {
        const double a = alpha(x, k), t = tau(x, k);
        grad[(T - 1) * 3 * nY + (k - 1)] += (a - 1.0) * sphere::inner(g, gk, nh12);
        grad[(T - 1) * (3 * nY + 1) + (k - 1)] = sphere::inner(g, gk, nh1) + t * sphere::inner(g, gk, nh12);
      }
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
// the times tau likewise (tau = t at the ends), and the detail amplitudes (1 at the ends).
Eigen::VectorXd refine(const Eigen::VectorXd& x, int T0, int n0, int T1, int n1, bool pre) {
  if (T0 == T1 && n0 == n1 && x.size() == PathProblem::size_for(T1, n1, pre)) return x;  // exactly (k / T * T need not be k)
  Eigen::VectorXd out = Eigen::VectorXd::Zero(PathProblem::size_for(T1, n1, pre));
  for (int k = 1; k < T1; ++k) out[(T1 - 1) * 3 * n1 + k - 1] = double(k) / T1;
  if (pre)
    for (int k = 1; k < T1; ++k) out[(T1 - 1) * (3 * n1 + 1) + k - 1] = 1.0;
  if (x.size() == 0) return out;
  if (pre) {
    auto coarse_alpha = [&](int k) { return k <= 0 || k >= T0 ? 1.0 : x[(T0 - 1) * (3 * n0 + 1) + k - 1]; };
    for (int k = 1; k < T1; ++k) {
      const double t = double(k) / T1 * T0;
      const int k0 = static_cast<int>(std::floor(t));
      const double a = t - k0;
      out[(T1 - 1) * (3 * n1 + 1) + k - 1] = (1 - a) * coarse_alpha(k0) + a * coarse_alpha(k0 + 1);
    }
  }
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

double offset_energy(const sphere::Grid& g, const Points& f1, const Points& f2, int steps, int degree, bool pre_shape,
                     const Eigen::VectorXd& x, Eigen::VectorXd& grad, std::vector<Points>* path) {
  ATLAS_REQUIRE(steps >= 2 && degree >= 0 && degree <= 30, "offset_energy: T >= 2 and 0 <= degree <= 30 needed");
  ATLAS_REQUIRE(f1.rows() == g.size() && f2.rows() == g.size(), "offset_energy: surfaces do not match the grid");
  PathProblem P(g, f1, f2, steps, degree, pre_shape);
  ATLAS_REQUIRE(x.size() == P.size(), "offset_energy: x has " + std::to_string(x.size()) + " entries, (T-1)(3 nY + 1 [+ 1]) = " +
                                          std::to_string(P.size()) + " needed");
  const double e = P(x, grad);
  if (path) {
    path->resize(steps + 1);
    for (int k = 0; k <= steps; ++k) (*path)[k] = P.surface(x, k);
  }
  return e;
}

namespace {
// Runs the levels; returns the offsets and the last level's problem data through `last`.
using LevelRun = PartialPath::State;

// Run levels run.next .. end - 1 of o (end = o.levels.size(): all); the path and its length are
// those of level end - 1, on its grid.
// cap > 0: the last level runs at most that many iterations (advance_partial).
void run_levels(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, bool keep_path,
                LevelRun& run, size_t end, int cap = 0);
}  // namespace

namespace {
// The ends a path joins: in the pre-shape space normalised (a registered surface, resampled
// through its re-parameterisation, drifts a few percent off unit area and off centre: measured
// area 0.973 and centroid 0.008 on a 36 x 72 grid; a path held inside the pre-shapes would pay for
// that drift in its last segment), otherwise as given.
Points path_end(const sphere::Grid& g, const Points& f, const PathOptions& o) {
  return o.pre_shape ? qmap::normalise(g, f) : f;
}
}  // namespace

double chord(const sphere::Grid& g, const Points& f1_in, const Points& f2_in, const PathOptions& o) {
  ATLAS_REQUIRE(f1_in.rows() == g.size() && f2_in.rows() == g.size(), "chord: surfaces do not match the grid");
  return sphere::norm(g, qmap::q_map(g, path_end(g, f2_in, o)) - qmap::q_map(g, path_end(g, f1_in, o)));
}

double straighten_length(const sphere::Grid& g, const Points& f1_in, const Points& f2_in, const PathOptions& o) {
  ATLAS_REQUIRE(!o.levels.empty(), "straighten_length: no levels");
  ATLAS_REQUIRE(f1_in.rows() == g.size() && f2_in.rows() == g.size(), "straighten_length: surfaces do not match the grid");
  const ThreadBudget budget;
  const Points f1 = path_end(g, f1_in, o), f2 = path_end(g, f2_in, o);
  LevelRun run;
  run_levels(g, f1, f2, o, false, run, o.levels.size());
  return run.last_length;
}

namespace {
// The checks every straightening entry point makes: sizes, finite values, levels.
void check_inputs(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, const char* who) {
  ATLAS_REQUIRE(f1.rows() == g.size() && f2.rows() == g.size(), std::string(who) + ": surfaces do not match the grid");
  if (!f1.allFinite() || !f2.allFinite()) throw NumericalError(std::string(who) + ": non-finite surface values");
  ATLAS_REQUIRE(!o.levels.empty(), std::string(who) + ": no levels");
  for (const auto& lv : o.levels)
    ATLAS_REQUIRE(lv.steps >= 1 && lv.degree >= 0 && lv.degree <= 30 && lv.coarse >= 1 && lv.max_iterations >= 1,
                  std::string(who) + ": levels need T >= 1, 0 <= degree <= 30, coarse >= 1, max_iterations >= 1");
  ATLAS_REQUIRE(o.levels.back().coarse == 1, std::string(who) + ": the last level must use the full grid");
}
PathResult finish_path(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, LevelRun& run);
}  // namespace

PartialPath straighten_partial(const sphere::Grid& g, const Points& f1_in, const Points& f2_in, const PathOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  tune_allocator();
  const ThreadBudget budget;
  check_inputs(g, f1_in, f2_in, o, "straighten_partial");
  ATLAS_REQUIRE(o.levels.size() >= 2, "straighten_partial: at least two levels are needed");
  const Points f1 = path_end(g, f1_in, o), f2 = path_end(g, f2_in, o);
  auto run = std::make_shared<LevelRun>();
  run_levels(g, f1, f2, o, false, *run, o.levels.size() - 1);
  run->last_path.clear();
  PartialPath p;
  p.length = run->last_length;
  p.state_ = run;
  p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

PartialPath advance_partial(const sphere::Grid& g, const Points& f1_in, const Points& f2_in, const PathOptions& o,
                            const PartialPath& start, int iterations) {
  const auto t0 = std::chrono::steady_clock::now();
  tune_allocator();
  const ThreadBudget budget;
  check_inputs(g, f1_in, f2_in, o, "advance_partial");
  ATLAS_REQUIRE(iterations >= 1, "advance_partial: iterations must be >= 1");
  ATLAS_REQUIRE(start.state_ && start.state_->next + 1 == o.levels.size(),
                "advance_partial: the start was not made by straighten_partial with these options");
  const Points f1 = path_end(g, f1_in, o), f2 = path_end(g, f2_in, o);
  auto run = std::make_shared<LevelRun>(*start.state_);
  run_levels(g, f1, f2, o, false, *run, o.levels.size(), iterations);
  run->next = o.levels.size() - 1;  // the last level goes on from here
  PartialPath p;
  p.length = run->last_length;
  p.state_ = run;
  p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

PathResult straighten_from(const sphere::Grid& g, const Points& f1_in, const Points& f2_in, const PathOptions& o,
                           const PartialPath& start) {
  const auto t0 = std::chrono::steady_clock::now();
  tune_allocator();
  const ThreadBudget budget;
  check_inputs(g, f1_in, f2_in, o, "straighten_from");
  ATLAS_REQUIRE(start.state_ && start.state_->next + 1 == o.levels.size(),
                "straighten_from: the start was not made by straighten_partial with these options");
  const Points f1 = path_end(g, f1_in, o), f2 = path_end(g, f2_in, o);
  LevelRun run = *start.state_;
  run_levels(g, f1, f2, o, true, run, o.levels.size());
  PathResult res = finish_path(g, f1, f2, o, run);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

PathResult straighten(const sphere::Grid& g, const Points& f1_in, const Points& f2_in, const PathOptions& o) {
  using clock = std::chrono::steady_clock;
  tune_allocator();
  const ThreadBudget budget;
  const auto t0 = clock::now();
  check_inputs(g, f1_in, f2_in, o, "straighten");
  const Points f1 = path_end(g, f1_in, o), f2 = path_end(g, f2_in, o);
  LevelRun run;
  run_levels(g, f1, f2, o, true, run, o.levels.size());
  PathResult res = finish_path(g, f1, f2, o, run);
  res.seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return res;
}

namespace {
// The figures of a straightened path (f1, f2 the ends it joins): energy and length, the linear
// path's, the chord, the area factors and the shooting vectors.
PathResult finish_path(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, LevelRun& run) {
  PathResult res;
  res.path = std::move(run.last_path);
  res.iterations = run.iterations;
  const PathStatus status = run.status;
  res.status = status;
  const int T = static_cast<int>(res.path.size()) - 1;
  path_energy(g, res.path, res.energy, res.length);
  std::vector<Points> lin(T + 1);
  for (int k = 0; k <= T; ++k) {
    lin[k] = (1 - double(k) / T) * f1 + (double(k) / T) * f2;
    if (o.pre_shape && k > 0 && k < T) lin[k] = qmap::normalise(g, lin[k]);
  }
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
    // in the pre-shape space: its tangent part, P v = d(normalise)_at[v] (qmap/q_derivative.h).
    // N(at + P v / T) = N(at + c v / T) for a scalar c, so exp (shape_space/exp_map.h, which steps
    // to N(mu + lambda v / T)) reaches the same first surface; T (F_1 - F_0) itself has a normal
    // part of a few percent (second order in the segment, large where a limb moves far)
    if (o.pre_shape) v = qmap::QDerivative(g, at).normalise_derivative(v);
    const double n = sphere::norm(g, qmap::dq(g, at, v));
    return n > 0 ? Points(v * (res.length / n)) : v;
  };
  res.shoot_a = shoot(res.path[0], res.path[1]);
  res.shoot_b = shoot(res.path[T], res.path[T - 1]);
  return res;
}
}  // namespace

namespace {
// The problem L-BFGS sees: the offsets in preconditioned coordinates y, x = D^{-1/2} (K^{-1/2} y)
// with d_j an estimate of the curvature of E along variable j (D, per harmonic and kind) and K the
// coupling of neighbouring surfaces in time (time_preconditioner, mixing each variable over its T-1
// copies), and E divided by the squared chord of the level's ends (a lower bound of E), so that
// the optimiser's tolerances are relative (LBFGS++ compares changes of E with max(1, |E|)).
struct ScaledProblem {
  PathProblem& P;
  Eigen::VectorXd inv_sqrt_d;  // 1 / sqrt(d_j)
  double inv_scale = 1;
  Eigen::MatrixXd M, Minv;     // time preconditioner over the T-1 interior surfaces (empty: none)
  // L-BFGS runs in z = sigma y: a common factor that only its first step sees (LBFGS++ starts with
  // a step of unit length; every later step is invariant under it); 1 except for a last level that
  // goes on after advance_partial and for its short probes (run_levels)
  double sigma = 1;
  // the start's evaluation, made before L-BFGS (it sets inv_scale), handed to its first call
  Eigen::VectorXd start_z, start_y, start_gx;
  double start_e = 0;
  // the last two evaluations (y, gradient in y): their secant gives the curvature at the end
  // (L-BFGS's own last secant when its last line search took its first trial, as it does near
  // the end of a run; otherwise a secant along the last search direction)
  Eigen::VectorXd y_last, g_last, y_prev, g_prev;
  // v: one value per variable; every variable kind has one value per interior surface k; mix
  // them over k with A (out_k = sum_j A_kj v_j)
  Eigen::VectorXd mix(const Eigen::VectorXd& v, const Eigen::MatrixXd& A) const {
    if (A.size() == 0) return v;
    const int T1 = P.T - 1, nc = 3 * P.nY;
    Eigen::VectorXd out(v.size());
    Eigen::Map<const Eigen::MatrixXd> V(v.data(), nc, T1);
    Eigen::Map<Eigen::MatrixXd>(out.data(), nc, T1).noalias() = V * A.transpose();
    for (long base = static_cast<long>(nc) * T1; base < v.size(); base += T1)
      out.segment(base, T1).noalias() = A * v.segment(base, T1);
    return out;
  }
  Eigen::VectorXd to_x(const Eigen::VectorXd& y) const { return mix(y, M).cwiseProduct(inv_sqrt_d); }
  Eigen::VectorXd to_y(const Eigen::VectorXd& x) const { return mix(x.cwiseQuotient(inv_sqrt_d), Minv); }
  // the gradient in y of the scaled energy, from the one in x
  Eigen::VectorXd gradient_y(const Eigen::VectorXd& gx) const { return mix(gx.cwiseProduct(inv_sqrt_d), M) * inv_scale; }  // M is symmetric
  double operator()(const Eigen::VectorXd& z, Eigen::VectorXd& gz) {
    Eigen::VectorXd y;
    Eigen::VectorXd gx;
    double e;
    if (start_z.size() == z.size() && z == start_z) {  // L-BFGS's first call: made already
      y = std::move(start_y);
      e = start_e;
      gx = std::move(start_gx);
      start_z.resize(0);
    } else {
      y = z / sigma;
      e = P(to_x(y), gx);
    }
    Eigen::VectorXd gy = gradient_y(gx);
    gz = gy / sigma;
    y_prev.swap(y_last);
    g_prev.swap(g_last);
    y_last = std::move(y);
    g_last = std::move(gy);
    return e * inv_scale;
  }
  // 1 / curvature along the last secant (L-BFGS's own initial inverse Hessian s'u / u'u), or 0
  double end_gamma() const {
    if (y_prev.size() != y_last.size() || y_last.size() == 0) return 0;
    const Eigen::VectorXd s = y_last - y_prev, u = g_last - g_prev;
    const double su = s.dot(u), uu = u.dot(u);
    return su > 0 && uu > 0 && std::isfinite(su / uu) ? su / uu : 0;
  }
};

// The time part of the energy's curvature: E = T sum_k ||Q_{k+1} - Q_k||^2 couples neighbouring
// surfaces through the second difference in k, the (T-1) x (T-1) matrix K = tridiag(-1, 2, -1),
// whose eigenvalues 4 sin^2(j pi / 2T) spread over a factor of about (2T / pi)^2 (26 at T = 8).
// With x = K^{-1/2} y (per variable, over k) the quadratic model in y has that spread removed.
// K = S diag(lambda) S with S the orthonormal sine transform, so K^{+-1/2} = S diag(lambda^{-+1/2}) S.
void time_preconditioner(int T, Eigen::MatrixXd& M, Eigen::MatrixXd& Minv) {
  const int n = T - 1;
  Eigen::MatrixXd S(n, n);
  Eigen::VectorXd lam(n);
  for (int j = 0; j < n; ++j) {
    lam[j] = 4 * std::pow(std::sin((j + 1) * std::numbers::pi / (2.0 * T)), 2);
    for (int k = 0; k < n; ++k) S(k, j) = std::sqrt(2.0 / T) * std::sin((j + 1) * (k + 1) * std::numbers::pi / T);
  }
  // normalised to the middle of the spectrum (a common factor is immaterial to L-BFGS)
  const double ref = 2.0;
  M = S * (lam / ref).cwiseSqrt().cwiseInverse().asDiagonal() * S.transpose();
  Minv = S * (lam / ref).cwiseSqrt().asDiagonal() * S.transpose();
}

// d for the harmonic coefficients of degree <= L (nY x 3 per interior surface, then the times):
// ||dQ[Y_lm e_c]||^2 at the middle of the linear path, and ||dQ[f2 - f1]||^2 for the times,
// computed once on the first level's grid (the offsets are harmonic coefficients, so the same
// numbers serve every grid). L-BFGS is invariant to a common factor; only the ratios matter.
detail::Curvature curvature(const sphere::Grid& g, const Points& f1, const Points& f2, int L, bool pre) {
  detail::Curvature c;
  c.L = L;
  const int nY = basis::sh_count(L);
  // in the pre-shape space the variables move N(G): their curvature is that of d(Q o N) at the
  // normalised mid surface (zero for the translations, which N removes: floored below)
  const qmap::QDerivative D(g, pre ? qmap::normalise(g, 0.5 * (f1 + f2)) : Points(0.5 * (f1 + f2)));
  auto push = [&](const Points& h) { return pre ? D.apply_normalised(h) : D.apply(h); };
  const Eigen::MatrixXd Y = basis::sh_values(L, g.points());
  c.coeff.resize(3 * nY);
  for (int d = 0; d < 3; ++d)
    for (int j = 0; j < nY; ++j) {
      Points col = Points::Zero(g.size(), 3);
      col.col(d) = Y.col(j);
      const Points p = push(col);
      c.coeff[d * nY + j] = sphere::inner(g, p, p);
    }
  const Points pd = push(f2 - f1);
  c.tau = sphere::inner(g, pd, pd);
  const basis::TangentTransform tr(g, std::max(L, 1));
  const Points mid = 0.5 * (f1 + f2);
  const Points pn = push(mid - tr.synthesise_scalar(tr.analyse_scalar(Eigen::MatrixXd(mid), L), L));
  c.alpha = sphere::inner(g, pn, pn);
  // floor: 1e-12 of the largest; in the pre-shape space 1e-3 of the mean, so that the flat
  // directions (translations) are not scaled up by 1e6 (their gradient is round-off)
  const double floor = pre ? 1e-3 * c.coeff.mean() : 1e-12 * std::max(c.coeff.maxCoeff(), c.tau);
  c.coeff = c.coeff.cwiseMax(floor);
  c.tau = std::max(c.tau, floor);
  c.alpha = std::max(c.alpha, floor);
  return c;
}
Eigen::VectorXd inv_sqrt_scales(const detail::Curvature& c, int T, int L, bool pre) {
  const int nY = basis::sh_count(L), nY0 = basis::sh_count(c.L);
  Eigen::VectorXd d(PathProblem::size_for(T, nY, pre));
  for (int k = 1; k < T; ++k) {
    for (int dim = 0; dim < 3; ++dim)
      for (int j = 0; j < nY; ++j) d[(k - 1) * 3 * nY + dim * nY + j] = c.coeff[dim * nY0 + j];
    d[(T - 1) * 3 * nY + k - 1] = c.tau;
    if (pre) d[(T - 1) * (3 * nY + 1) + k - 1] = c.alpha;
  }
  return d.cwiseSqrt().cwiseInverse();
}

// the stopping rule compares the energy with the one this many iterations before
constexpr int kPast = 5;

void run_levels(const sphere::Grid& g, const Points& f1, const Points& f2, const PathOptions& o, bool keep_path,
                LevelRun& out, size_t end, int cap) {
  Eigen::VectorXd& x = out.x;
  int& T_prev = out.T_prev;
  int& n_prev = out.n_prev;
  PathStatus& status = out.status;
  detail::Curvature& curv = out.curv;
  int max_degree = 0;
  for (const auto& lv : o.levels) max_degree = std::max(max_degree, lv.degree);
  for (size_t li = out.next; li < end; ++li) {
    const int T = o.levels[li].steps, L = o.levels[li].degree;
    const sphere::Grid lg = sphere::level_grid(g, o.levels[li].coarse);
    Points a = sphere::transfer(g, lg, f1), b = sphere::transfer(g, lg, f2);
    // in the pre-shape space the ends must be pre-shapes on the level's grid too: on a coarse grid
    // the quadrature gives them an area a few percent off 1, and interior surfaces held at area 1
    // between them bend the coarse path away from the fine one (measured: longer than the line)
    if (o.pre_shape && lg != g) {
      a = qmap::normalise(lg, a);
      b = qmap::normalise(lg, b);
    }
    const auto level_start = std::chrono::steady_clock::now();
    const int iterations_before = out.iterations;
    PathProblem P(lg, a, b, T, L, o.pre_shape);
    x = refine(x, T_prev, n_prev, T, P.nY, o.pre_shape);  // the identity when the level goes on (advance_partial)
    const bool last = li + 1 == o.levels.size();
    int max_iterations = o.levels[li].max_iterations;
    if (last) {
      max_iterations -= out.last_level_iterations;
      if (cap > 0) max_iterations = std::min(max_iterations, cap);
    }
    if (T > 1 && !(last && out.last_level_done) && max_iterations >= 1) {
      LBFGSpp::LBFGSParam<double> param;
      param.m = 8;
      param.epsilon = 1e-10;
      param.epsilon_rel = 1e-10;
      param.past = kPast;
      param.delta = 2 * o.rel_tol;
      param.max_iterations = max_iterations;
      param.max_linesearch = 40;
      param.linesearch = LBFGSpp::LBFGS_LINESEARCH_BACKTRACKING_STRONG_WOLFE;
      double fx = 0;
      if (curv.L < 0) curv = curvature(lg, a, b, max_degree, o.pre_shape);
      ScaledProblem S{P, inv_sqrt_scales(curv, T, L, o.pre_shape), 1.0, {}, {}};
      if (o.levels[li].precondition) time_preconditioner(T, S.M, S.Minv);
      // the start through the scaled variables, evaluated once (L-BFGS's first call reuses it)
      Eigen::VectorXd y = S.to_y(x), g0;
      const double e0 = P(S.to_x(y), g0);
      // a path whose energy is at round-off level (two copies of one surface) is straight already
      const double floor = 1e-20 * std::max(sphere::inner(lg, P.q1, P.q1), sphere::inner(lg, P.q2, P.q2));
      const bool at_floor = !(e0 > floor);
      // E is divided by the squared chord, a lower bound of it (E >= l^2 >= chord^2), so that
      // LBFGS++'s test |f_{k-5} - f_k| <= delta max(f_k, 1) is exactly relative, and since
      // E = l^2 near the geodesic, delta = 2 rel_tol stops when the length has changed by less
      // than rel_tol of itself over the last 5 iterations
      const Points dq = P.q2 - P.q1;
      const double c2 = sphere::inner(lg, dq, dq);
      S.inv_scale = at_floor || !std::isfinite(e0) ? 1.0 : (c2 > floor ? 1.0 / c2 : 1.0 / e0);
      S.start_y = y;
      S.start_gx = std::move(g0);
      S.start_e = e0;
      // the first step: LBFGS++ moves by 1 in its variables, 1e2-1e3 times too long here (three or
      // four evaluations of backtracking at every level's start). A last level that goes on after
      // advance_partial takes instead the Newton step of the curvature its own run ended with
      // (1 / gamma, same grid, same variables), and so does a probe of advance_partial shorter than
      // the stopping rule's look-back, with the curvature of the previous level if it had the same
      // T and degree (the coarse grid's). Other levels keep LBFGS++'s step: a curvature carried
      // over from a coarser level made some first steps far too short, and the stopping rule (the
      // length unchanged over kPast iterations) then stopped the level early (measured: log maps
      // off by 2e-2 where they are 5e-6 now); a probe that short cannot meet that rule.
      const bool goes_on = last && out.last_level_iterations > 0;
      const bool short_probe = last && cap > 0 && cap < kPast;
      if ((goes_on || short_probe) && out.end_gamma > 0 && out.gamma_T == T && out.gamma_nY == P.nY) {
        const double gnorm = S.gradient_y(S.start_gx).norm();
        if (gnorm > 0 && std::isfinite(gnorm)) S.sigma = 1.0 / (out.end_gamma * gnorm);
        if (!(S.sigma > 0) || !std::isfinite(S.sigma)) S.sigma = 1;
      }
      y *= S.sigma;
      // LBFGS++'s gradient tests (||g|| <= epsilon, ||g|| <= epsilon_rel ||x||) read in y as before
      param.epsilon /= S.sigma;
      param.epsilon_rel /= S.sigma * S.sigma;
      S.start_z = y;
      if (at_floor) {
        status = PathStatus::Converged;
        if (last) out.last_level_done = true;
      } else {
        LBFGSpp::LBFGSSolver<double, LBFGSpp::LineSearchNocedalWright> solver(param);
        try {
          const int it = solver.minimize(S, y, fx);
          out.iterations += it;
          status = it >= max_iterations ? PathStatus::MaxIterations : PathStatus::Converged;
          if (last) {
            out.last_level_iterations += it;
            out.last_level_done = status == PathStatus::Converged || out.last_level_iterations >= o.levels[li].max_iterations;
          }
        } catch (const std::exception& e) {
          if (std::getenv("ATLAS_DEBUG_PATH")) fprintf(stderr, "line search: %s\n", e.what());
          // the line search could not improve further (at round-off level): keep the best point
          status = PathStatus::LineSearchStopped;
          if (last) out.last_level_done = true;
        }
      }
      x = P.best_x.size() == x.size() ? P.best_x : S.to_x(y / S.sigma);
      if (const double gamma = S.end_gamma(); gamma > 0) {
        out.end_gamma = gamma;
        out.gamma_T = T;
        out.gamma_nY = P.nY;
      }
      if (std::getenv("ATLAS_DEBUG_PATH"))
        fprintf(stderr, "path level %zu: T %d L %d grid %d x %d: %d iterations, %d evaluations, %.3f s, E %.9g -> %.9g\n", li, T, L,
                lg.n_theta(), lg.n_phi(), out.iterations - iterations_before, P.evaluations,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - level_start).count(), e0, P.best_f);
    }
    T_prev = T;
    n_prev = P.nY;
    out.next = li + 1;
    if (li + 1 == end) {
      std::vector<Points> path(T + 1);
      for (int k = 0; k <= T; ++k) path[k] = P.surface(x, k);
      double e = 0;
      path_energy(lg, path, e, out.last_length);
      if (keep_path) out.last_path = std::move(path);
    }
  }
}
}  // namespace

}  // namespace atlas::geodesic

#include "atlas/stats/karcher_mean.h"

#include <chrono>
#include <exception>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/shape_space/tangent_space.h"

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#else
inline int omp_get_thread_num() { return 0; }
#endif

namespace atlas::stats {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// All shapes' log maps at mu, warm-started from `previous` (may be empty). The shapes are spread
// over the threads (one log map per thread; the log maps' own loops then run on one thread each):
// on 2 cores that is ~30% faster than one log map after the other on both threads, whose short
// loops do not scale. Each log map is deterministic whatever the thread count, so the result is
// too. Progress is reported from the calling thread, in order, as each shape finishes.
std::vector<shape_space::LogResult> log_all(const shape_space::PreShape& mu, const std::vector<shape_space::PreShape>& shapes,
                                            const shape_space::LogOptions& o,
                                            const std::vector<shape_space::LogResult>& previous, int iteration,
                                            const std::function<void(const KarcherProgress&)>& progress, bool parallel,
                                            int& log_maps) {
  const int n = static_cast<int>(shapes.size());
  std::vector<shape_space::LogResult> out(shapes.size());
  std::vector<std::exception_ptr> errors(shapes.size());
  int done = 0;
  ThreadBudget budget;
#pragma omp parallel for schedule(dynamic, 1) num_threads(budget.threads()) if (parallel && budget.threads() > 1 && n > 1)
  for (int i = 0; i < n; ++i) {
    try {
      const Points warm = static_cast<size_t>(i) < previous.size() ? previous[static_cast<size_t>(i)].registration.gamma : Points();
      shape_space::LogResult r = shape_space::log_map(mu, shapes[static_cast<size_t>(i)], o, warm);
      r.path.path.clear();  // the path's surfaces are not needed later; keep memory at O(N) per shape
      out[static_cast<size_t>(i)] = std::move(r);
    } catch (...) {
      errors[static_cast<size_t>(i)] = std::current_exception();
    }
#pragma omp critical(karcher_progress)
    {
      ++done;
      if (progress && omp_get_thread_num() == 0) progress({iteration, done, n, log_maps + done, nullptr});
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  log_maps += n;
  if (progress) progress({iteration, n, n, log_maps, nullptr});
  return out;
}

struct Stats {
  Points vbar;
  KarcherIteration it;
};

Stats summarise(const shape_space::PreShape& mu, const std::vector<shape_space::LogResult>& logs) {
  Stats s;
  s.vbar = Points::Zero(mu.surface().rows(), 3);
  for (const auto& l : logs) {
    s.vbar += l.v;
    s.it.sum_squares += l.distance * l.distance;
  }
  s.vbar /= static_cast<double>(logs.size());
  // the geodesics leave the pre-shape space (their inner surfaces are neither centred nor of unit
  // area), so the shooting vectors have a part normal to it that the renormalisation of a step
  // would undo: the gradient on the pre-shape space is the tangent part of vbar
  s.vbar = shape_space::project_tangent(mu, s.vbar);
  s.it.gradient_norm = shape_space::norm(mu, s.vbar);
  s.it.spread = std::sqrt(s.it.sum_squares / static_cast<double>(logs.size()));
  return s;
}

shape_space::PreShape step_along(const shape_space::PreShape& mu, const Points& v, const KarcherOptions& o, bool& exp_ok,
                                 double& seconds) {
  exp_ok = false;
  const auto t0 = std::chrono::steady_clock::now();
  struct Timer {
    std::chrono::steady_clock::time_point t0;
    double& out;
    ~Timer() { out += seconds_since(t0); }
  } timer{t0, seconds};
  if (o.exp_step) {
    // a failed Newton solve ends the exp at once: the linear step below is the fallback (the
    // shots after such a failure converged once in ten on the TOSCA cats, after 2-9 s)
    shape_space::ExpOptions eo = shape_space::ExpOptions::matching(o.log.path);
    eo.stop_on_failed_step = true;
    const shape_space::ExpResult e = shape_space::exp_map(mu, v, eo);
    if (e.status == shape_space::ExpStatus::Converged && e.f.allFinite()) {
      exp_ok = true;
      return shape_space::PreShape::normalised(mu.shared_grid(), e.f, mu.landmarks());
    }
  }
  return shape_space::PreShape::normalised(mu.shared_grid(), mu.surface() + v, mu.landmarks());
}

}  // namespace

const char* to_string(KarcherStatus s) {
  switch (s) {
    case KarcherStatus::Converged: return "converged";
    case KarcherStatus::MaxIterations: return "max_iterations";
    case KarcherStatus::NoDescent: return "no_descent";
  }
  return "?";
}

shape_space::LogOptions KarcherOptions::default_log() {
  shape_space::LogOptions o;
  o.path = geodesic::PathOptions();
  o.path.levels.back().max_iterations = 200;
  // the mean steps along the shooting vectors, which converge more slowly than the length the
  // distance's rel_tol is set for: stop on a length change of 5e-7 (E to 1e-6, as before)
  o.path.rel_tol = 5e-7;
  return o;
}

int closest_to_extrinsic_mean(const std::vector<shape_space::PreShape>& shapes) {
  ATLAS_REQUIRE(!shapes.empty(), "closest_to_extrinsic_mean: no shapes");
  const Eigen::VectorXd& w = shapes.front().grid().weights();
  Points mean = Points::Zero(shapes.front().q().rows(), 3);
  for (const auto& s : shapes) mean += s.q();
  mean /= static_cast<double>(shapes.size());
  int best = 0;
  double best_d = INFINITY;
  for (size_t i = 0; i < shapes.size(); ++i) {
    const double d = (w.asDiagonal() * (shapes[i].q() - mean).rowwise().squaredNorm()).sum();
    if (d < best_d) {  // strict: the first of equals wins (deterministic)
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

KarcherResult karcher_mean(const std::vector<shape_space::PreShape>& shapes, const KarcherOptions& o,
                           const std::function<void(const KarcherProgress&)>& progress) {
  ATLAS_REQUIRE(!shapes.empty(), "karcher_mean: no shapes");
  ATLAS_REQUIRE(o.max_iterations >= 0 && o.max_halvings >= 0, "karcher_mean: negative iteration limits");
  ATLAS_REQUIRE(o.tolerance >= 0 && o.step > 0 && std::isfinite(o.step), "karcher_mean: tolerance >= 0 and step > 0 needed");
  for (const auto& s : shapes)
    ATLAS_REQUIRE(s.grid() == shapes.front().grid(), "karcher_mean: the shapes are on different grids");
  const auto t0 = std::chrono::steady_clock::now();
  const int start = closest_to_extrinsic_mean(shapes);
  KarcherResult r{shapes[static_cast<size_t>(start)], start, {}, {}, KarcherStatus::MaxIterations, 0};
  auto t_it = std::chrono::steady_clock::now();
  int log_maps = 0;
  r.logs = log_all(r.mean, shapes, o.log, {}, 0, progress, o.parallel_shapes, log_maps);
  Stats cur = summarise(r.mean, r.logs);
  cur.it.seconds = seconds_since(t_it);
  r.trace.push_back(cur.it);
  if (progress) progress({0, static_cast<int>(shapes.size()), static_cast<int>(shapes.size()), log_maps, &r.trace.back()});
  for (int iter = 1;; ++iter) {
    if (cur.it.gradient_norm <= o.tolerance * cur.it.spread) {
      r.status = KarcherStatus::Converged;
      break;
    }
    if (iter > o.max_iterations) {
      r.status = KarcherStatus::MaxIterations;
      break;
    }
    t_it = std::chrono::steady_clock::now();
    double s = o.step;
    bool accepted = false;
    int rejected = 0;
    double exp_seconds = 0;
    for (int h = 0; h <= o.max_halvings; ++h, s /= 2) {
      bool exp_ok = true;
      shape_space::PreShape candidate = step_along(r.mean, s * cur.vbar, o, exp_ok, exp_seconds);
      std::vector<shape_space::LogResult> logs = log_all(candidate, shapes, o.log, r.logs, iter, progress, o.parallel_shapes, log_maps);
      Stats next = summarise(candidate, logs);
      if (next.it.sum_squares <= cur.it.sum_squares) {
        next.it.step = s;
        next.it.rejected = rejected;
        next.it.exp_converged = exp_ok;
        next.it.exp_seconds = exp_seconds;
        next.it.seconds = seconds_since(t_it);
        r.mean = std::move(candidate);
        r.logs = std::move(logs);
        cur = std::move(next);
        accepted = true;
        break;
      }
      ++rejected;
    }
    if (!accepted) {
      r.status = KarcherStatus::NoDescent;
      break;
    }
    r.trace.push_back(cur.it);
    if (progress) progress({iter, static_cast<int>(shapes.size()), static_cast<int>(shapes.size()), log_maps, &r.trace.back()});
  }
  r.seconds = seconds_since(t0);
  return r;
}

}  // namespace atlas::stats

#pragma once
/// The Karcher (intrinsic) mean of pre-shapes under the elastic shape distance (Kurtek et al.
/// 2013, sec. 4.2): mu minimises F(mu) = sum_i d(mu, f_i)^2. Gradient descent in the shape space:
/// at the iterate mu, log_map every shape (register it onto mu, straighten, read the shooting
/// vector v_i with ||v_i||_mu = d_i); the gradient of F / 2N is -vbar, vbar = (1/N) sum_i v_i; step
/// to mu' = exp_mu(s vbar) (shape_space/exp_map.h), renormalised to the pre-shape space.
///
/// Step size rule: s = KarcherOptions::step (1: the full Karcher step), halved while F rises (at
/// most max_halvings times; then the iterate stays and the status is NoDescent), so F never rises
/// between accepted iterates. Stopping rule: ||vbar||_mu <= tolerance x spread, spread =
/// sqrt(F / N) (the gradient small against the shapes' distances to the mean: scale-free), or
/// max_iterations. Start: the shape whose q-map is closest (L2) to the mean of the q-maps.
/// Each shape's registration starts from its gamma of the previous iterate (warm start).
///
/// Inputs: N >= 1 pre-shapes on one grid with one landmark layout. Cost: (iterations + rejected
/// steps + 1) x N log maps plus one exp map per step; deterministic whatever the thread count.
/// @throws InvalidArgument (no shapes, different grids or landmarks), NumericalError.
#include <functional>
#include <string>
#include <vector>

#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/log_map.h"
#include "atlas/shape_space/pre_shape.h"

namespace atlas::stats {

struct KarcherOptions {
  /// Each shape's log map. Default: the distance's straightening (geodesic::PathOptions()) with
  /// up to 200 L-BFGS iterations on the last level instead of 60 and rel_tol 5e-7 instead of
  /// 2e-4 (the shooting vectors converge more slowly than the length): the shooting vectors then
  /// place the mean of two shapes at their geodesic midpoint to 0.3% of d (60: 14%), at about
  /// half the cost of LogOptions::tight_path(), which gives the same mean.
  shape_space::LogOptions log = default_log();
  int max_iterations = 12;
  double tolerance = 0.1;   ///< stop when ||vbar||_mu <= tolerance x sqrt(F / N)
  double step = 1.0;        ///< first trial step along vbar
  int max_halvings = 2;     ///< step halvings while F rises
  bool exp_step = true;     ///< step with exp_map (false: mu + s vbar, renormalised)
  bool parallel_shapes = true;  ///< one log map per thread (false: one after the other, each on all threads)
  static shape_space::LogOptions default_log();
};

/// One accepted iterate: F, the gradient norm and spread at it, the step that led to it.
struct KarcherIteration {
  double sum_squares = 0;    ///< F = sum_i d_i^2
  double gradient_norm = 0;  ///< ||vbar||_mu
  double spread = 0;         ///< sqrt(F / N)
  double step = 0;           ///< s of the step that reached this iterate (0 for the start)
  int rejected = 0;          ///< trial steps rejected before it (F rose)
  bool exp_converged = true; ///< false: exp_map did not converge and the linear step was used
  double exp_seconds = 0;    ///< time in exp_map for this iterate's trial steps (the rest: log maps)
  double seconds = 0;        ///< time spent on this iterate (its log maps and step)
};

enum class KarcherStatus { Converged, MaxIterations, NoDescent };
const char* to_string(KarcherStatus s);

/// Reported after each shape's log map and after each iterate.
struct KarcherProgress {
  int iteration = 0;            ///< 0: the start
  int shapes_done = 0, shapes = 0;  ///< log maps of this round (one trial iterate) finished, of all
  /// Log maps finished since the start, every round counted (rejected trial steps included): at
  /// most (max_iterations x (max_halvings + 1) + 1) x shapes, usually (iterations + 1) x shapes.
  int log_maps = 0;
  const KarcherIteration* accepted = nullptr;  ///< set when an iterate was accepted
};

struct KarcherResult {
  shape_space::PreShape mean;
  int start = 0;                       ///< index of the starting shape
  std::vector<KarcherIteration> trace; ///< trace[0]: the start
  /// Every shape's log map at the final mean (path surfaces dropped): v (the shooting vector),
  /// distance, registration (gamma, rotation) and the registered surface.
  std::vector<shape_space::LogResult> logs;
  KarcherStatus status = KarcherStatus::MaxIterations;
  double seconds = 0;
};

KarcherResult karcher_mean(const std::vector<shape_space::PreShape>& shapes, const KarcherOptions& opts = {},
                           const std::function<void(const KarcherProgress&)>& progress = {});

/// The index of the shape whose q-map is closest in L2 (grid quadrature) to the mean q-map.
int closest_to_extrinsic_mean(const std::vector<shape_space::PreShape>& shapes);

}  // namespace atlas::stats

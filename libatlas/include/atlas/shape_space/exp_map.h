#pragma once
/// The exponential map of the pre-shape space under the pull-back metric: geodesic shooting from
/// mu with initial velocity v, as the discrete Euler-Lagrange equation of the path energy that path
/// straightening minimises (geodesic/path_straightening.h), E = T sum_k ||Q(F_{k+1}) - Q(F_k)||^2:
///
///   F_0 = mu,  F_1 = mu + lambda v / T,  and for k = 1..T-1, F_{k+1} = 2 F_k - F_{k-1} + D_k with
///   P dQ_{F_k}^* [ Q(F_{k+1}) - 2 Q(F_k) + Q(F_{k-1}) ] = 0,
///
/// the stationarity of E in F_k restricted to the same correction space as the straightened path:
/// harmonic fields of degree <= L in each coordinate (translations included) and v itself (P is
/// the L2 projection on that space). Each step is a Newton iteration whose linear systems
/// (the Gauss-Newton matrix at F_k, dQ_{F_k}^* dQ_{F_k} on that space) are solved by conjugate
/// gradients preconditioned with the exact matrix at mu (Cholesky). The scale lambda is found by
/// a secant iteration so that the path's length equals ||v||_mu: then the shooting vector that
/// log_map reads off the path, T (F_1 - F_0) rescaled to the length, is v again, and
/// exp(log(f)) = f, log(exp(v)) = v hold up to the solver tolerances when T and L match the last
/// level of the straightening (ExpOptions::matching). With T steps the discrete geodesic is
/// second-order accurate in 1/T. Cost: about (T-1) x (Newton steps) x (CG iterations) dQ
/// applications per shot, 2-3 shots; deterministic whatever the thread count.
#include <string>
#include <vector>

#include "atlas/geodesic/path_straightening.h"
#include "atlas/shape_space/pre_shape.h"

namespace atlas::shape_space {

struct ExpOptions {
  int steps = 8;                 ///< T, the path's steps (the default straightening's last level)
  int degree = 8;                ///< L, degree of the harmonic corrections (likewise)
  double newton_tolerance = 1e-9;   ///< a step is solved when its Newton update moves Q by less than this x the segment
  int max_newton = 20;           ///< Newton iterations per step
  int max_cg = 400;              ///< CG iterations per Newton iteration
  double length_tolerance = 1e-8;   ///< |length - ||v||_mu| <= this x ||v||_mu
  int max_shots = 8;             ///< secant iterations on lambda
  /// Shoot within the pre-shape space (every F_k centred and of unit area, F_{k+1} = N(2 F_k -
  /// F_{k-1} + D_k) and the stationarity taken through the normalisation), as path straightening
  /// does with geodesic::PathOptions::pre_shape [true]; false: through all surfaces.
  bool pre_shape = true;
  /// Give up at the first step whose Newton solve ends with its last update above 1e-3 of the
  /// segment (a solve that failed, not a near miss of newton_tolerance): status NotConverged at
  /// once, f the last surface reached, instead of finishing that shot and trying more (false).
  /// For callers with a fallback (the Karcher mean's linear step): measured on the TOSCA cats'
  /// mean, such a failure was followed by a converged exp once in ten, after 2-9 s of shots.
  bool stop_on_failed_step = false;
  /// T and L of the last level of a straightening (so that exp and log are inverse).
  static ExpOptions matching(const geodesic::PathOptions& path);
};

enum class ExpStatus { Converged, NotConverged, Degenerate };
const char* to_string(ExpStatus s);

struct ExpResult {
  Points f;                    ///< exp_mu(v) = F_T, #N x 3 (not normalised: the path leaves the pre-shape space)
  std::vector<Points> path;    ///< F_0 = mu, ..., F_T
  double length = 0;           ///< sum_k ||Q(F_{k+1}) - Q(F_k)||, = ||v||_mu on success
  double energy = 0;           ///< T sum_k ||Q(F_{k+1}) - Q(F_k)||^2 (energy / length^2 = 1: constant speed)
  double lambda = 1;           ///< the scale of the first step
  int shots = 0, newton_iterations = 0, cg_iterations = 0;
  double max_residual = 0;     ///< largest final Newton update over the steps, relative to its segment
  double min_area_factor = 0;  ///< min over path surfaces and nodes of |a| 4 pi / area
  ExpStatus status = ExpStatus::Converged;
  double seconds = 0;
};

/// exp_mu(v) for a tangent vector v (#N x 3) at mu. v = 0 gives mu itself.
/// @throws InvalidArgument (size, options), NumericalError (non-finite v).
/// Outcomes that are not errors (a Newton solve or the length iteration not reaching its
/// tolerance, a surface collapsing along the path: v too long for this mu) are statuses.
ExpResult exp_map(const PreShape& mu, const Points& v, const ExpOptions& opts = {});

}  // namespace atlas::shape_space

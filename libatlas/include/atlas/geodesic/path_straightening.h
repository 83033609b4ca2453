#pragma once
/// Geodesics between two registered surfaces under the pull-back of the L2 metric on q-maps, by
/// path straightening (Kurtek et al. 2013, sec. 2.3; method and figures in docs/geodesics.md).
///
/// A path of T+1 surfaces F_0 = f1, ..., F_T = f2 (f2 already registered to f1) has
///   energy  E = T sum_k || Q(F_{k+1}) - Q(F_k) ||^2,   length  l = sum_k || Q(F_{k+1}) - Q(F_k) ||,
/// with E >= l^2 and equality for constant speed. The interior surfaces are the linear path plus
/// offsets in real spherical harmonics of degree <= L (each coordinate), F_k = (1 - t_k) f1 +
/// t_k f2 + sum c_klm Y_lm, centred and scaled to unit area (PathOptions::pre_shape, the default:
/// the path stays in the pre-shape space), and E is minimised over the offsets by L-BFGS (LBFGS++, strong-Wolfe (Nocedal-Wright)
/// line search) with the exact gradient (the adjoint of dQ, qmap/q_derivative.h), coarse to fine
/// in T and L. The geodesic distance is the length of the straightened path.
#include <memory>
#include <string>
#include <vector>

#include "atlas/sphere/grid.h"

namespace atlas::geodesic {

struct PathLevel {
  int steps;        ///< T
  int degree;       ///< harmonic degree of the offsets
  int coarse = 1;   ///< run on sphere::level_grid(grid, coarse) (1 = the full grid; nested for an
                    ///< odd factor dividing both sizes, else about size / coarse, ends interpolated)
  int max_iterations = 150;  ///< L-BFGS iterations
  /// Precondition in time [true]: E couples neighbouring surfaces through the second difference
  /// in k, and L-BFGS runs in variables where that coupling is the identity (docs/geodesics.md).
  /// It reaches the length's tolerance in about half the iterations; false: the plain scaled
  /// variables (on a non-convex E the two may end in different local minima).
  bool precondition = true;
};

struct PathOptions {
  /// Levels, coarse to fine; the last one gives the path (its T) and must use the full grid.
  /// The offsets are harmonic coefficients, so they carry over between grids unchanged.
  std::vector<PathLevel> levels = {{4, 4, 3, 150}, {8, 8, 3, 150}, {8, 8, 1, 60}};
  /// A level stops when the path's length has changed by less than this (relative) over the last
  /// 5 iterations (tested on E = l^2: |E_{k-5} - E_k| <= 2 rel_tol E_k). The length's own error
  /// is then of the same size (measured 0.4-0.9 rel_tol on the real pairs, docs/geodesics.md).
  double rel_tol = 2e-4;
  /// true: the path stays in the pre-shape space (every interior surface centred and of unit
  /// area: F_k = normalise(G_k), G_k the linear part plus offsets; Kurtek et al. 2013 sec. 2.2),
  /// so that geodesics between pre-shapes, their midpoints and shooting vectors are pre-shape
  /// quantities. false: the path runs through all surfaces (shorter or equal, not scale-free).
  bool pre_shape = true;
};

enum class PathStatus { Converged, MaxIterations, LineSearchStopped };
const char* to_string(PathStatus s);

struct PathResult {
  std::vector<Points> path;        ///< T+1 surfaces, #N x 3 each
  double length = 0, energy = 0;   ///< of the straightened path
  double linear_length = 0, linear_energy = 0;  ///< of the linear path (same T)
  double chord = 0;                ///< || Q(f1) - Q(f2) ||, a lower bound of the length
  double min_area_factor = 0;      ///< min over path surfaces and nodes of |a| 4 pi / area (1 = uniform)
  double linear_min_area_factor = 0;
  std::vector<double> areas, linear_areas;  ///< surface area of each F_k
  /// Shooting vectors at f1 and at f2 (#N x 3), metric norm = length: T (F_1 - F_0) (and at f2
  /// likewise), in the pre-shape space its tangent part P_f1 [T (F_1 - F_0)]
  /// (qmap::QDerivative::normalise_derivative), rescaled.
  Points shoot_a, shoot_b;
  int iterations = 0;
  PathStatus status = PathStatus::MaxIterations;
  double seconds = 0;
  /// E / length^2 (1 for a constant-speed path).
  double speed_ratio() const { return length > 0 ? energy / (length * length) : 1.0; }
};

/// Straighten the path between f1 and f2 (#N x 3 each, normalised, f2 registered to f1). In the
/// pre-shape space (the default) both are normalised again first, and the path joins those.
/// @throws InvalidArgument (sizes, options), NumericalError (non-finite input).
PathResult straighten(const sphere::Grid& grid, const Points& f1, const Points& f2, const PathOptions& opts = {});

/// The length of the path straightened with `opts`, measured on the grid of its last level (which
/// may be coarse, unlike straighten()). Used to compare candidate registrations cheaply.
double straighten_length(const sphere::Grid& grid, const Points& f1, const Points& f2, const PathOptions& opts);

/// A straightening stopped before its last level: what the symmetric shape distance computes for
/// both registration directions (then a few iterations into the last level, advance_partial) to
/// choose one by `length`, before it finishes the chosen one only.
/// straighten_from(g, f1, f2, o, straighten_partial(g, f1, f2, o)) gives what straighten(g, f1, f2, o) gives, bit for bit (its `seconds` aside: the last level's and the
/// figures'); `length` is the path's length after the levels before the last, on the grid of the
/// last of them (straighten_length of those levels), or, after advance_partial, on the full grid
/// after its iterations of the last level. Needs at least two levels.
struct PartialPath {
  double length = 0;
  double seconds = 0;
  struct State;                        ///< the offsets and scales the last level starts from
  std::shared_ptr<const State> state_;
};
PartialPath straighten_partial(const sphere::Grid& grid, const Points& f1, const Points& f2, const PathOptions& opts);
/// `start` (from straighten_partial or from this) taken up to `iterations` (>= 1) more L-BFGS
/// iterations into the last level, on the full grid; `length` is then the path's length there
/// (a far better estimate of the final length than the coarse levels' one: docs/geodesics.md,
/// "Choosing the direction"). straighten_from goes on from the result with a fresh L-BFGS (its
/// memory is not carried over, so the path is not an uninterrupted run's: it stops by the same
/// rule, measured within 1e-4 of its length); the iterations taken here count against the
/// level's max_iterations, and a level that converged within them is not run again. Cost: up to `iterations` iterations of the last
/// level. @throws InvalidArgument when `start` does not stop before these options' last level.
PartialPath advance_partial(const sphere::Grid& grid, const Points& f1, const Points& f2, const PathOptions& opts,
                            const PartialPath& start, int iterations);
/// @throws InvalidArgument when `start` was not made by straighten_partial (or advance_partial)
/// with options of as many levels.
PathResult straighten_from(const sphere::Grid& grid, const Points& f1, const Points& f2, const PathOptions& opts,
                           const PartialPath& start);

/// ||Q(F_0) - Q(F_T)|| for the ends straighten() joins (f1 and f2, normalised again in the
/// pre-shape space): the length of every discrete path between them is at least this (triangle
/// inequality on its segments), so it bounds the geodesic distance below (docs/statistics.md).
double chord(const sphere::Grid& grid, const Points& f1, const Points& f2, const PathOptions& opts = {});

/// Path energy and length of given surfaces (T+1 of them).
void path_energy(const sphere::Grid& grid, const std::vector<Points>& path, double& energy, double& length);

/// The objective one level of straighten() minimises, E(x), and its exact gradient (`grad`,
/// resized), over the offsets x: (T-1) blocks of nY x 3 harmonic coefficients (nY = (L+1)^2,
/// coordinate outer), then the T-1 times tau_k, then (pre_shape) the T-1 amplitudes alpha_k of
/// the detail of f1 and f2 - f1 beyond degree L. Exposed for the gradient's finite-difference
/// test and for experiments; `path` (if non-null) receives the surfaces F_0..F_T.
double offset_energy(const sphere::Grid& grid, const Points& f1, const Points& f2, int steps, int degree, bool pre_shape,
                     const Eigen::VectorXd& x, Eigen::VectorXd& grad, std::vector<Points>* path = nullptr);

}  // namespace atlas::geodesic

#pragma once
/// A mirror-symmetric spherical embedding of a nearly mirror-symmetric mesh, for symmetry analysis
/// (shape_space/symmetry.h, docs/statistics.md "Symmetric embedding").
///
/// The area-preserving embedding of a mirror-symmetric mesh is in general not symmetric: the
/// mirror image of the grid surface is then a strongly re-parameterised copy, which registration
/// recovers only in part, and that part is scored as asymmetry (TOSCA's cat0 and dog0, exactly
/// symmetric meshes, score 0.12 and 0.16). This moves the embedding phi towards one with
/// phi(T v) = sigma(phi(v)), where sigma(x, y, z) = (x, -y, z) is the mirror of S^2 and T v the
/// mirror partner of vertex v on the mesh: the closest point of the mesh to v's reflection H x_v,
/// H the reflection of R^3 that best maps the landmarks onto their partners (Procrustes against
/// the reflected landmarks with the pairs swapped). Each step moves every free vertex a fraction t
/// of the way to sigma(phi(T v)) (phi(T v) by barycentric interpolation, renormalised), the
/// landmarks held on their (mirror-symmetric) targets; a step that tips faces over is untangled
/// (param/sphere_untangle.h, uniform reference triangles, a few rings around the tipped faces),
/// and halved when that fails; an accepted step lets t grow. Where these steps stop short of the
/// tolerance (their budget, step count or step size spent) on a nearly symmetric mesh (mirror gap up to pull_max_mirror_gap),
/// they run again after a pull (SymmetrizeOptions::pull_sweeps) and the more symmetric result is
/// kept. The result has no tipped-over face.
/// With `max_mirror_gap`, a mesh that its reflection maps far from itself (the mean distance of a
/// reflected vertex to the mesh above it, over the bounding-box diagonal) is skipped after the
/// closest points (`skipped`, the input returned).
/// Deterministic (serial; the work is capped by counts, not by time). Cost: the closest points
/// once (O(#V log #F)), then per step O(#V) and an untangling when faces tip over: 0.6 s on
/// TOSCA's cat0 (27.9k vertices), 10-34 s on articulated poses (mostly until the caps); where the
/// pull runs, up to 600 sweeps of O(#V) and the steps again (two to three times as long).
#include <limits>
#include <utility>
#include <vector>

#include "atlas/core/types.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::param {

/// The largest untangling budget (SymmetrizeOptions::total_untangle_iterations) and number of
/// pull sweeps that check_symmetrize_options accepts (the command and the Python binding take the
/// same ranges): beyond them a run is hours long, most likely a typing error.
inline constexpr int kMaxUntangleBudget = 100000000;
inline constexpr int kMaxPullSweeps = 1000000;

struct SymmetrizeOptions {
  double first_step = 0.02;   ///< t of the first step (grows by 1.2-1.5 after each accepted step, up to 1/2)
  double min_step = 0.005;    ///< below this (after halvings) the steps stop
  int max_steps = 60;         ///< steps at most
  double tolerance = 1e-3;    ///< stop when the mean chord |phi(v) - sigma(phi(T v))| falls below this
  int untangle_rings = 3;     ///< rings around the tipped-over faces that the untangling moves
  int untangle_iterations = 20000;  ///< L-BFGS iterations per untangling
  /// The steps stop once the untanglings have used this many L-BFGS iterations in all: a cap on
  /// the work that, unlike a time limit, gives the same result on any machine
  int total_untangle_iterations = 30000;
  /// Skip meshes whose mirror gap (SymmetrizeResult::mirror_gap) exceeds this (default: none). A
  /// speed knob, not a safeguard: with TOSCA's class landmarks the gap is 0-6e-4 for the symmetric
  /// poses 0 and 0.003-0.067 for the others, and on 12 of those (gaps 0.003-0.060) the symmetric
  /// embedding still lowered 9 scores, by 1-27%, the largest gap among them 0.034; it took 10-34 s
  /// each against 0.7 s for a score (docs/statistics.md, "Symmetric embedding")
  double max_mirror_gap = std::numeric_limits<double>::infinity();
  /// When the steps stop short of `tolerance` (and the mirror gap is at most
  /// pull_max_mirror_gap), a second path: first the pull, relaxation sweeps
  /// (param::relax_towards) that draw every free vertex towards sigma(phi(T v)) with this weight
  /// while lowering the embedding energy (no face tips over), at most `pull_sweeps`, stopped when
  /// the mean chord is at or below `tolerance` or has fallen by less than `pull_gain` of itself over
  /// the last `pull_window` sweeps; then the steps again (their own untangling budget). The path
  /// with the shorter final chord is kept. 0 sweeps: the steps alone (the behaviour before)
  int pull_sweeps = 600;
  double pull_weight = 4.0;
  int pull_window = 20;
  double pull_gain = 0.01;
  /// The pull runs only on meshes whose mirror gap is at most this. Measured on TOSCA
  /// (docs/statistics.md, "Symmetric embedding"): at gaps 0-0.0054 it lowered the scores by 5-44%,
  /// at 0.015-0.060 (articulated and deformed poses, whose mirror partners T are poor) it left
  /// them between 1% lower and 19% higher (the path is chosen by chord, not by score), at two to
  /// three times the time
  double pull_max_mirror_gap = 0.01;
  double area_weight = 2.0;   ///< the embedding energy's area weight theta (param/spherical_embedding.h)
};

struct SymmetrizeResult {
  Points embedding;              ///< #V x 3 unit vectors, every face positively oriented, landmarks on their targets
  double mirror_gap = 0;         ///< mean distance of a reflected vertex to the mesh / bounding-box diagonal (0: exactly symmetric)
  double asymmetry_before = 0;   ///< mean chord |phi(v) - sigma(phi(T v))| of the input embedding
  double asymmetry_after = 0;    ///< the same for the result
  int pull_sweeps = 0;           ///< sweeps of the pull (0: the steps alone converged, or no pull)
  double asymmetry_pulled = 0;   ///< the mean chord after the pull (asymmetry_before without one)
  bool pulled = false;           ///< the result is the pull's path (its chord was the shorter)
  int steps = 0, rejected = 0;   ///< the kept path's accepted steps, and steps whose untangling failed (then halved)
  int untangle_iterations = 0;   ///< L-BFGS iterations of all the untanglings (both paths)
  bool converged = false;        ///< asymmetry_after <= tolerance
  bool skipped = false;          ///< mirror_gap > max_mirror_gap (or not finite): no steps, `embedding` is the input
  double seconds = 0;
};

/// Checks `opts` as symmetrise_embedding does, so that a caller can refuse bad options before
/// any work (symmetry_in_atlas does: there a failing symmetric embedding only leaves the stored
/// embedding's score standing). @throws InvalidArgument naming the first bad option: a step
/// outside (0, 1/2], a non-positive min_step, negative counts, tolerance or gaps (NaN included),
/// pull_window below 1, pull_gain outside [0, 1), a negative or non-finite weight.
void check_symmetrize_options(const SymmetrizeOptions& opts);

/// @param mesh       the surface (closed, consistently oriented)
/// @param embedding  #V x 3 its spherical embedding (no tipped-over face)
/// @param landmarks  n vertex ids; with `pairs` (indices into them) they define the reflection H
/// @param pairs      left/right pairs (at least one)
/// @param targets    n x 3 the landmarks' positions on S^2 (the embedding carries them there), a
///                   mirror-symmetric layout: sigma(targets[pi(j)]) = targets[j]
/// @throws InvalidArgument (sizes, ids, no pairs, a layout that is not mirror-symmetric, an input
///         embedding with a tipped-over face, bad options: a step outside (0, 1/2], negative
///         counts or tolerance, a budget or pull sweeps above kMaxUntangleBudget / kMaxPullSweeps,
///         a negative or NaN max_mirror_gap).
SymmetrizeResult symmetrise_embedding(const mesh::TriMesh& mesh, const Points& embedding, const std::vector<int>& landmarks,
                                      const std::vector<std::pair<int, int>>& pairs, const Points& targets,
                                      const SymmetrizeOptions& opts = {});

}  // namespace atlas::param

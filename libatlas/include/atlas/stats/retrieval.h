#pragma once
/// Retrieval: the K candidates nearest to a query by the elastic shape distance
/// (shape_space::shape_distance), with the geodesics of the candidates that provably cannot enter
/// the top K skipped. The result equals the brute-force ranking (every distance computed, sorted by
/// distance, ties by candidate index), bit for bit (docs/statistics.md, "Retrieval").
///
/// Algorithm. (1) Register every candidate pair (both directions in the symmetric mode), all
/// candidates in parallel. (2) The lower bound of each candidate: the chord ||Q(f1) - Q(f2*)||
/// after registration, less a rounding slack (chord_rounding_factor), the minimum of the two
/// directions in the symmetric mode. The distance is the length sum_k ||Q(F_{k+1}) - Q(F_k)|| of
/// a discrete path from F_0 = f1 to F_T = f2* (both normalised again in the pre-shape space:
/// geodesic::chord uses the same ends), which the triangle inequality bounds below by the chord. (3) Candidates in order of (bound, index); the first K geodesics are computed, then
/// rounds of `batch` candidates, until the next candidate's bound exceeds the K-th smallest
/// distance found so far: it and every later one have a distance above it, so they cannot enter
/// the top K. The geodesic step is shape_space::finish_distance on the stored registrations,
/// shape_distance's own second stage, so the distance is shape_distance's bit for bit (tested).
///
/// Deterministic: every registration and geodesic is; the rounds depend on K and `batch`, not on
/// the thread count, so the ranking and the number of geodesics skipped do not either.
/// Cost: 1 or 2 registrations per candidate, plus one geodesic (quick paths and the final path)
/// per computed candidate. Memory: the registered surfaces, 1 or 2 x #N x 3 per candidate.
#include <functional>
#include <vector>

#include "atlas/shape_space/pre_shape.h"
#include "atlas/shape_space/shape_distance.h"

namespace atlas::stats {

struct RetrievalOptions {
  int k = 3;                              ///< neighbours wanted (>= 1; more than the candidates: all)
  /// The distance. Its `landmarks` are replaced by the query's standard landmark positions.
  shape_space::DistanceOptions distance;
  bool brute_force = false;  ///< compute every geodesic (the reference ranking; nothing skipped)
  int batch = 2;             ///< after the first K, geodesics computed side by side per round (>= 1)
  /// Per candidate: true = d(query, candidate) (the candidate registered onto the query), false =
  /// d(candidate, query) (the argument order of pipeline::classify_mesh). Empty = all false. Only
  /// the one-way distance depends on it; the symmetric one only at an exact tie of its quick paths.
  std::vector<bool> query_first;
};

struct RetrievalCandidate {
  double lower_bound = 0;     ///< proven: <= distance
  double chord = 0;           ///< ||Q(f1) - Q(f2*)|| of the first direction (f2 registered onto f1)
  double reverse_chord = -1;  ///< of the other direction (symmetric mode; -1 otherwise)
  /// | ||q_query|| - ||q_candidate|| |, available before any registration. A lower bound of the
  /// distance in the continuum (the norm is invariant under rotations and re-parameterisations),
  /// but NOT proven for the computed distance (resampling f2 o gamma changes the discrete norm):
  /// reported for study, never used to skip.
  double norm_gap = 0;
  bool computed = false;      ///< the geodesic was computed
  double distance = -1;       ///< when computed; -1 otherwise
  bool flipped = false;       ///< the geodesic runs from f2 to the registered f1 (symmetric mode)
  double registration_seconds = 0, geodesic_seconds = 0;  ///< thread time of this candidate
};

struct RetrievalResult {
  std::vector<int> nearest;        ///< min(K, candidates) candidate indices, nearest first (ties: smaller index)
  std::vector<double> distances;   ///< their distances
  std::vector<RetrievalCandidate> candidates;  ///< per candidate, in input order
  int computed = 0;                ///< geodesics computed
  int skipped = 0;                 ///< geodesics skipped (candidates - computed)
  double skipped_fraction() const { return computed + skipped > 0 ? double(skipped) / (computed + skipped) : 0.0; }
  double seconds = 0, registration_seconds = 0, geodesic_seconds = 0;  ///< wall time: all, stage 1, stage 2
};

/// What nearest_shapes reports (from the calling thread) as it goes.
struct RetrievalProgress {
  int registered = 0, candidates = 0;  ///< candidates registered, of all
  int geodesics = 0;                   ///< geodesics computed so far
};

/// The K nearest candidates to `query`. All pre-shapes on grids of the same size with the same
/// number of landmarks. @throws InvalidArgument (no candidates, K < 1, batch < 1, sizes,
/// query_first of the wrong size), and what registration and path straightening throw.
RetrievalResult nearest_shapes(const shape_space::PreShape& query, const std::vector<shape_space::PreShape>& candidates,
                               const RetrievalOptions& opts = {},
                               const std::function<void(const RetrievalProgress&)>& progress = {});

/// The factor (1 - g) / (1 + g), g = m u / (1 - m u), u = 2^-53, m = 3 N + T + 8, by which the
/// computed chord is multiplied to give a bound of the computed path length that holds despite
/// rounding (N grid nodes, T path steps; proof in docs/statistics.md). About 1 - 7e-12 on the
/// default grid.
double chord_rounding_factor(int grid_size, int steps);

}  // namespace atlas::stats

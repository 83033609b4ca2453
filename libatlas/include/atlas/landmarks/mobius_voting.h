#pragma once
/// Landmarks carried from shape A to shape B by signature candidates and Mobius voting (Lipman &
/// Funkhouser 2009, as the paper's sec. 3.4 uses it; ../shared/reference/algorithms.md (k)).
///
/// Inputs per shape: its spherical parameterisation (a #V x 3 embedding on S^2, e.g.
/// param::embed_on_sphere without landmarks) and a per-vertex signature (#V x T, e.g.
/// hks_descriptor). B also gives a pool of candidate vertices (e.g. its HKS maxima plus
/// farthest-point samples).
///  1. Candidates: for each A landmark, the `candidates` pool vertices of B with the nearest
///     signatures (Euclidean distance of the rows).
///  2. Voting: `votes` random triplets of A landmarks, each with a random candidate triplet on B;
///     the Mobius maps sending each triplet (stereographic images of the sphere points) to the
///     cube roots of unity; A's samples (its landmarks and `a_samples`) and B's pool mapped;
///     mutually nearest pairs (chordal distance on the Riemann sphere); the deformation error is
///     their mean distance leaving out the triplet's own three (which the maps align exactly);
///     when at least a third of A's other samples pair, each landmark's mutual pair gets the vote
///     1 / (eps + error).
///     Mobius maps preserve orientation, so a left-right flip of a symmetric shape gets few votes
///     when both parameterisations have the same orientation (embed_on_sphere's do).
///  3. Configurations: one distinct candidate per A landmark; a beam search over the landmarks
///     (each among its best-voted candidates) keeps the `beam` best sums of votes; those are
///     ranked by their consistency (for every triplet of landmarks, the Mobius maps of the triplet
///     and its partners, and the mean chordal misfit of the other landmarks; averaged over the
///     triplets; with `geodesic` distances, the mean relative change of the landmarks' pairwise
///     distances plus mobius_weight x that misfit), and the best `configurations` are returned,
///     most consistent first. (Small problems are enumerated instead of beam-searched.)
/// Deterministic for a seed. Cost: O(votes x (n + pool)) plus the beam search; milliseconds to a
/// second for n <= 10 and pools of a few hundred. Errors: InvalidArgument (fewer than 3
/// landmarks, sizes that disagree, an empty pool, bad options).
#include <cstdint>
#include <vector>

#include "atlas/core/types.h"
#include "atlas/mesh/laplace_beltrami.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::landmarks {

struct MatchShape {
  Points sphere;               ///< #V x 3, unit vectors
  Eigen::MatrixXd signature;   ///< #V x T
};

struct MatchOptions {
  int candidates = 6;          ///< per A landmark
  int votes = 20000;           ///< sampled triplets
  int configurations = 5;      ///< returned
  double eps = 1e-3;           ///< in the vote 1 / (eps + error) (chordal units)
  std::uint64_t seed = 1;
  int beam = 256;              ///< partial assignments kept by the search (when not enumerated)
  double mobius_weight = 0.1;  ///< with geodesic distances: weight of the Mobius misfit in the ranking
  /// weight of the dense orientation vote in pipeline::match_shapes' final ranking (cost = error -
  /// orientation_weight x vote; landmarks/orientation_vote.h); 0 = rank by `error` alone.
  /// match_landmarks itself, which has no meshes, does not vote. Chosen on TOSCA's detected
  /// landmarks (docs/landmarks.md): 0 / 0.2 / 0.5 put 74% / 95.5% / 98.7% of them within
  /// 0.05 sqrt(area) over 31 pairs (the human 25% / 100% / 100%).
  double orientation_weight = 0.5;
};

/// Geodesic distances for the ranking (optional): among A's landmarks (n x n) and among B's
/// pool points (pool x pool), in the same units on both shapes (e.g. divided by sqrt(area)).
struct MatchDistances {
  Eigen::MatrixXd a, b;
};

struct MatchConfiguration {
  std::vector<int> vertices;   ///< B vertex per A landmark, in A's order
  double score = 0;            ///< sum of votes
  double error = 0;            ///< consistency: mean over landmark triplets of the others' chordal misfit
  double orientation = 0;      ///< dense orientation vote in [-1, 1] (pipeline::match_shapes; 0 when not voted)
  double cost = 0;             ///< the ranking cost: `error`, minus orientation_weight x `orientation` where voted
};

struct MatchResult {
  std::vector<MatchConfiguration> configurations;  ///< best first
  std::vector<std::vector<int>> candidates;        ///< per A landmark: its B candidates
};

/// @param a_landmarks  vertex ids of A (>= 3, distinct)
/// @param b_pool       candidate vertex ids of B (>= 3)
/// @param a_samples    more vertices of A (e.g. farthest-point samples) that measure how well a
///                     triplet's maps align the shapes; the landmarks always take part
MatchResult match_landmarks(const MatchShape& a, const std::vector<int>& a_landmarks, const MatchShape& b,
                            const std::vector<int>& b_pool, const MatchOptions& opts = {},
                            const std::vector<int>& a_samples = {}, const MatchDistances* geodesic = nullptr);

/// Distances along the edges (Dijkstra) between every pair of `vertices`: #vertices x #vertices.
Eigen::MatrixXd edge_distance_matrix(const mesh::TriMesh& mesh, const std::vector<int>& vertices);

/// A multi-scale signature: log HKS at each time (unit area), each column centred on its mean
/// over the vertices (so shapes compare without a global offset). #V x times.size().
Eigen::MatrixXd hks_descriptor(const mesh::LaplaceSpectrum& spectrum, const std::vector<double>& times = {0.02, 0.05, 0.1, 0.2});

/// `count` vertices by farthest-point sampling along the edges (Dijkstra), starting from `seeds`
/// (kept, first) or vertex 0.
std::vector<int> farthest_points(const mesh::TriMesh& mesh, int count, const std::vector<int>& seeds = {});

}  // namespace atlas::landmarks

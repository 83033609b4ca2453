#pragma once
/// Does a landmark correspondence keep the surfaces' orientation? A dense vote that tells a
/// configuration of landmarks from its mirror image on a left-right symmetric shape.
///
/// Why: on a mirror-symmetric shape (a human with hands and feet as landmarks) the left-right swap
/// of the landmarks keeps every geodesic distance between them and the cross-ratio of any four, so
/// no test on the landmarks alone tells it apart (docs/landmarks.md). The swap shows densely: it
/// implies a correspondence of the surfaces that reverses their orientation.
///
/// The vote. Each landmark j gives a field d_j on A and, through the configuration, on B (e.g. the
/// geodesic distance from the landmark). At a vertex x and for two landmarks i, j, the sign
/// s_ij(x) = sign((grad d_i x grad d_j) . n(x)) (n the outward vertex normal) is the turning sense
/// of the two fields' level lines. An orientation-preserving correspondence that keeps the fields
/// (a near-isometry) keeps s_ij. For each sample p of A (on which the pair i, j with the largest
/// |sin| of the gradients' angle is used, if that is at least `min_sine`), the vertices of B come
/// in two sheets, s_ij = s_ij(p) and the opposite; c_same and c_opp are the smallest descriptor
/// costs on each sheet, the cost of vertex v being sum_j (d_j(p) - d_j(v))^2 +
/// signature_weight * |sig(p) - sig(v)|^2. The sample votes (c_opp - c_same) / (c_opp + c_same)
/// (in [-1, 1]); the result is the mean over the samples that vote. On a symmetric body the
/// distances match p's on both sides (front and back): the signature (e.g. the heat kernel
/// signature) decides which side is nearer, so the true configuration gets a positive vote and
/// its mirror swap the opposite one. Measured on TOSCA's david (docs/landmarks.md): +0.12 to +0.16
/// for the true configurations, -0.11 to -0.18 for their swaps.
///
/// Inputs: A's and B's meshes (consistently oriented, outward normals), their fields (#V x m) and
/// signatures (#V x T, the same T), A's sample vertices, and for each configuration the column of
/// B's fields that belongs to each of A's fields (so one set of B fields serves several
/// configurations). Output: one vote per configuration. Deterministic (whatever the thread count).
/// Cost: O(samples x #V_B x (n + T)) per configuration, with early exits; 0.1 s for 300 samples of
/// a 50k-vertex B with n = 4. Errors: InvalidArgument (sizes that disagree, a column or sample out
/// of range, fewer than 2 fields).
#include <vector>

#include "atlas/core/types.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::landmarks {

struct OrientationVoteOptions {
  double min_sine = 0.3;          ///< a sample votes when two of its fields' gradients make at least this |sin|
  double signature_weight = 1.0;  ///< of the signature in the descriptor cost, against the fields
};

/// @param a_fields    #V_A x n, A's fields (e.g. distances from its landmarks), n >= 2
/// @param a_samples   vertices of A that vote
/// @param b_fields    #V_B x m, B's fields
/// @param columns     per configuration, n column indices into b_fields (A's field j <-> column columns[c][j])
/// @return            per configuration, the mean vote in [-1, 1] (0 when no sample votes)
std::vector<double> orientation_votes(const mesh::TriMesh& a, const Eigen::MatrixXd& a_fields, const Eigen::MatrixXd& a_signature,
                                      const std::vector<int>& a_samples, const mesh::TriMesh& b, const Eigen::MatrixXd& b_fields,
                                      const Eigen::MatrixXd& b_signature, const std::vector<std::vector<int>>& columns,
                                      const OrientationVoteOptions& opts = {});

}  // namespace atlas::landmarks

#pragma once
/// The most typical shape of a collection, by its landmarks' geodesic distances: the shape to set
/// the collection's standard landmark layout (every other shape's embedding is warped onto it).
///
/// Why: the first shape of a collection fixes the layout (param::parameterise_shape without
/// targets), and every other shape's landmarks are moved there. A pose whose landmark geometry is
/// atypical makes every other embedding warp far, and the true maps between the embeddings then
/// compress parts of the sphere beyond what registration's Jacobian floor allows (docs/evaluation.md,
/// "Why cat4 stays": with TOSCA's cat4 setting the layout the held-out cats gave 0.036, with the
/// typical pose 0.027).
///
/// Spread of shape a: the mean over the other shapes b of the mean relative difference of the
/// landmark-to-landmark distances, |D_a(i,j) - D_b(i,j)| / ((D_a(i,j) + D_b(i,j)) / 2) over the
/// pairs i < j. The typical shape is the medoid, the shape of least spread (the first on ties).
/// Intrinsic and scale-free when the distances are in units of sqrt(area); no ground truth used.
/// Inputs: one n x n matrix per shape (scaled_landmark_distances), the
/// same landmarks in the same order. Cost: O(shapes^2 n^2). Errors: InvalidArgument (no shape,
/// matrices of different or non-square sizes, fewer than 2 landmarks, non-finite or negative
/// entries).
#include <vector>

#include "atlas/core/types.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::landmarks {

/// The input of a shape: the geodesic distances along the edges (Dijkstra) between its landmark
/// vertices, divided by sqrt(area of the mesh). n x n. Cost: n Dijkstras.
/// @throws InvalidArgument (a landmark out of range, a mesh of zero area).
Eigen::MatrixXd scaled_landmark_distances(const mesh::TriMesh& mesh, const std::vector<int>& landmark_vertices);

/// Per shape, its spread (see above); 0 for a single shape.
std::vector<double> landmark_distance_spread(const std::vector<Eigen::MatrixXd>& distances);

/// The index of the shape of least spread (the first of equals).
int typical_shape(const std::vector<Eigen::MatrixXd>& distances);

}  // namespace atlas::landmarks

#pragma once
/// TriMesh: the plain triangle-mesh value type used throughout libatlas.
#include <cstdint>

#include "atlas/core/types.h"

namespace atlas::mesh {

/// A triangle mesh as two arrays.
/// V: #V x 3 vertex positions (input length units). F: #F x 3 vertex indices (0-based),
/// counter-clockwise seen from outside when the mesh is well oriented.
/// No invariant is enforced: use check_mesh() to learn what the arrays describe.
struct TriMesh {
  Points V;
  Faces F;
};

/// #V x 3 per-vertex RGB colours, 0..255.
using VertexColors = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// Area of every face (#F), in input length units squared. Cost O(#F).
Eigen::VectorXd face_areas(const TriMesh& mesh);

/// Signed volume enclosed by the mesh (positive when faces are oriented outward). Cost O(#F).
double signed_volume(const TriMesh& mesh);

/// Length of the bounding-box diagonal of the vertices (0 for an empty mesh).
double bbox_diagonal(const TriMesh& mesh);

}  // namespace atlas::mesh

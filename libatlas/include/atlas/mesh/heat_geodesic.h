#pragma once
/// Geodesic distance on a triangle mesh by the heat method (Crane, Weischedel & Wardetzky 2013):
/// a short heat flow from the source, its normalised gradient field, and a Poisson solve whose
/// solution has that field as gradient. The source may be a vertex or any point inside a face
/// (barycentric coordinates): its heat is spread over the face's three vertices by those weights,
/// and the distance is shifted so that its interpolated value at the source is 0.
///
/// Accuracy: first order in the edge length; on unit icospheres the mean error against the
/// great-circle distance is 3.1% at 2.5k vertices and 1.7% at 10k (tests/unit/heat_geodesic_test.cpp;
/// larger time factors gain little: 1.4% at 4). Build:
/// two sparse Cholesky factorisations, O(#V^1.5) for surface meshes; each query: two sparse
/// triangular solves and O(#F) work.
#include <memory>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

class HeatGeodesic {
 public:
  /// @param time_factor  the heat time is time_factor x (mean edge length)^2 [1]
  /// @throws InvalidArgument for an empty mesh or a bad index, NumericalError if a factorisation
  ///         fails (a degenerate mesh).
  explicit HeatGeodesic(const TriMesh& mesh, double time_factor = 1.0);
  ~HeatGeodesic();
  HeatGeodesic(HeatGeodesic&&) noexcept;
  HeatGeodesic& operator=(HeatGeodesic&&) noexcept;

  /// Distance (mesh units) from the point with barycentric coordinates `bary` in `face` to every
  /// vertex (#V). @throws InvalidArgument for a bad face id.
  Eigen::VectorXd from_point(int face, const Vec3& bary) const;
  /// Distance from a vertex to every vertex.
  Eigen::VectorXd from_vertex(int vertex) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace atlas::mesh

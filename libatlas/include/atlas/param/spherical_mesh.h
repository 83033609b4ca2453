#pragma once
/// A triangle mesh with a spherical embedding (one unit vector per vertex), evaluated as a map
/// S^2 -> R^3: point location by a bucket grid in (theta, phi) over the spherical triangles, then
/// barycentric interpolation in the chord plane of the containing triangle (the ray from the
/// origin through the query point meets the flat triangle (u_a, u_b, u_c)).
/// Building costs O(#F + buckets); each query O(1) on average. Resampling a grid of N nodes is
/// O(N + #F). A SphericalMesh is a sphere::SurfaceSource, so registration can read a mesh directly
/// (barycentric interpolation of the original vertices: no already resampled grid is resampled).
#include "atlas/mesh/tri_mesh.h"
#include "atlas/sphere/grid.h"
#include "atlas/sphere/surface_source.h"

namespace atlas::param {

class SphericalMesh final : public sphere::SurfaceSource {
 public:
  /// @param mesh    the surface (V in R^3, F)
  /// @param sphere  #V x 3 unit vectors: where each vertex sits on S^2 (no flipped triangles)
  /// @throws InvalidArgument on size mismatch or non-unit embedding vectors.
  SphericalMesh(mesh::TriMesh mesh, Points sphere);

  /// Surface points at unit query points (#P x 3). A query outside every triangle (a gap from a
  /// non-bijective embedding) uses the nearest triangle by chord distance.
  Points evaluate(const Points& queries) const override;

  /// Per-vertex values (#V x C) at unit query points (#P x 3), with the same point location and
  /// weights as evaluate(): one location for any number of channels. @throws InvalidArgument when
  /// values does not have a row per vertex.
  Eigen::MatrixXd interpolate(const Points& queries, const Eigen::MatrixXd& values) const;

  /// The face containing a unit point and its barycentric coordinates (face -1 if none).
  int locate(const Vec3& s, Vec3& bary) const;

  /// Sample the surface on a grid (#N x 3).
  Points resample(const sphere::Grid& grid) const { return evaluate(grid.points()); }

  const mesh::TriMesh& mesh() const { return mesh_; }
  const Points& embedding() const { return sphere_; }
  /// Number of spherical triangles that are not positively oriented (tipped_faces below).
  int flipped_triangles() const;

 private:
  mesh::TriMesh mesh_;
  Points sphere_;
  int nb_theta_ = 0, nb_phi_ = 0;
  std::vector<std::vector<int>> buckets_;
  int bucket_of(double theta, double phi) const;
  // the face and clamped, renormalised barycentric weights used at a query (the nearest face's
  // centroid in a gap)
  int weights(const Vec3& query, Vec3& bary) const;
};

/// The faces of F whose corners in U (#V x 3 unit vectors) are not positively oriented:
/// det[u_a, u_b, u_c] <= 0, or not a number. O(#F).
int tipped_faces(const Faces& F, const Points& U);

}  // namespace atlas::param

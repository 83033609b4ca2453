#pragma once
/// Closest point on a triangle mesh: a bounding-volume hierarchy over the faces (median splits
/// along the longest axis), queried branch-and-bound. Build O(#F log #F); a query is O(log #F)
/// for points near the surface. Read-only after construction, so queries may run in parallel.
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

struct SurfacePoint {
  int face = -1;             ///< containing face
  Vec3 bary = Vec3::Zero();  ///< barycentric coordinates in that face (sum 1, each >= 0)
  Vec3 point = Vec3::Zero(); ///< the closest point
  double distance = 0.0;     ///< Euclidean distance from the query
};

class ClosestPoint {
 public:
  /// @throws InvalidArgument for a mesh without faces or with an index out of range.
  explicit ClosestPoint(const TriMesh& mesh);
  SurfacePoint query(const Vec3& p) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  ///< children, or -1 for a leaf
    int begin = 0, end = 0;     ///< face range in order_ (leaves)
  };
  TriMesh mesh_;
  std::vector<Node> nodes_;
  std::vector<int> order_;
  int build(int begin, int end, std::vector<Vec3>& centroids);
};

/// Closest point on triangle (a, b, c) to p, with barycentric coordinates (Ericson, RTCD 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary);

}  // namespace atlas::mesh

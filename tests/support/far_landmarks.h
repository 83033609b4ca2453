#pragma once
/// Far-apart landmarks on a mesh for stress tests and benchmarks: greedy farthest-point sampling of
/// the vertices in Euclidean distance, the first landmark at the vertex of largest x (ties: the
/// lowest id). Deterministic. O(n x #V).
#include <algorithm>
#include <limits>
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::test {

inline std::vector<int> farthest_point_landmarks(const mesh::TriMesh& m, int n) {
  std::vector<int> out;
  const Eigen::Index nv = m.V.rows();
  if (n <= 0 || nv == 0) return out;
  Eigen::Index first = 0;
  m.V.col(0).maxCoeff(&first);
  out.push_back(static_cast<int>(first));
  Eigen::VectorXd d = (m.V.rowwise() - m.V.row(first)).rowwise().norm();
  while (static_cast<int>(out.size()) < std::min<Eigen::Index>(n, nv)) {
    Eigen::Index next = 0;
    d.maxCoeff(&next);
    out.push_back(static_cast<int>(next));
    d = d.cwiseMin((m.V.rowwise() - m.V.row(next)).rowwise().norm());
  }
  return out;
}

}  // namespace atlas::test

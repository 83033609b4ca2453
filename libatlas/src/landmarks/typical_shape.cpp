// The most typical shape of a collection by landmark distances (see typical_shape.h).
#include "atlas/landmarks/typical_shape.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "atlas/core/error.h"
#include "atlas/landmarks/mobius_voting.h"

namespace atlas::landmarks {

Eigen::MatrixXd scaled_landmark_distances(const mesh::TriMesh& mesh, const std::vector<int>& landmark_vertices) {
  for (int v : landmark_vertices)
    if (v < 0 || v >= mesh.V.rows())
      throw InvalidArgument("scaled_landmark_distances: landmark vertex " + std::to_string(v) + " out of range (" +
                            std::to_string(mesh.V.rows()) + " vertices)");
  const double area = mesh::face_areas(mesh).sum();
  if (!(area > 0)) throw InvalidArgument("scaled_landmark_distances: the mesh has no area");
  return edge_distance_matrix(mesh, landmark_vertices) / std::sqrt(area);
}

std::vector<double> landmark_distance_spread(const std::vector<Eigen::MatrixXd>& d) {
  if (d.empty()) throw InvalidArgument("landmark_distance_spread: no shapes");
  const Eigen::Index n = d.front().rows();
  if (n < 2) throw InvalidArgument("landmark_distance_spread: fewer than 2 landmarks");
  for (size_t a = 0; a < d.size(); ++a) {
    if (d[a].rows() != n || d[a].cols() != n)
      throw InvalidArgument("landmark_distance_spread: shape " + std::to_string(a) + " has a " + std::to_string(d[a].rows()) +
                            " x " + std::to_string(d[a].cols()) + " distance matrix, expected " + std::to_string(n) + " x " +
                            std::to_string(n));
    if (!d[a].allFinite() || (d[a].array() < 0).any())
      throw InvalidArgument("landmark_distance_spread: shape " + std::to_string(a) + " has non-finite or negative distances");
  }
  const size_t m = d.size();
  std::vector<double> spread(m, 0.0);
  if (m == 1) return spread;
  for (size_t a = 0; a < m; ++a) {
    for (size_t b = 0; b < m; ++b) {
      if (a == b) continue;
      double sum = 0;
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = i + 1; j < n; ++j) {
          const double x = d[a](i, j), y = d[b](i, j), mean = 0.5 * (x + y);
          sum += mean > 0 ? std::abs(x - y) / mean : 0.0;
        }
      spread[a] += sum / static_cast<double>(n * (n - 1) / 2);
    }
    spread[a] /= static_cast<double>(m - 1);
  }
  return spread;
}

int typical_shape(const std::vector<Eigen::MatrixXd>& distances) {
  const std::vector<double> s = landmark_distance_spread(distances);
  return static_cast<int>(std::min_element(s.begin(), s.end()) - s.begin());
}

}  // namespace atlas::landmarks

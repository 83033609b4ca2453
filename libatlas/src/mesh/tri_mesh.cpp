#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

Eigen::VectorXd face_areas(const TriMesh& m) {
  Eigen::VectorXd a(m.F.rows());
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    a[f] = 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

double signed_volume(const TriMesh& m) {
  double v = 0.0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    v += p0.dot(p1.cross(p2));
  }
  return v / 6.0;
}

double bbox_diagonal(const TriMesh& m) {
  if (m.V.rows() == 0) return 0.0;
  return (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm();
}

}  // namespace atlas::mesh

// Heat-method geodesics against closed forms: great-circle distances on the unit sphere, from a
// vertex and from a point inside a face.
#include <cmath>

#include "atlas/mesh/heat_geodesic.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("heat geodesics on the unit sphere match great-circle distances", "[mesh][geodesic]") {
  double prev = 0;
  for (int level : {4, 5}) {
    const mesh::TriMesh m = synth::icosphere(level);
    const mesh::HeatGeodesic hg(m);
    // a point inside face 17
    const Vec3 b(0.2, 0.5, 0.3);
    const Vec3 s = (b[0] * m.V.row(m.F(17, 0)) + b[1] * m.V.row(m.F(17, 1)) + b[2] * m.V.row(m.F(17, 2))).transpose().normalized();
    const Eigen::VectorXd d = hg.from_point(17, b);
    double err = 0, worst = 0;
    int n = 0;
    for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
      const double exact = std::acos(std::clamp(s.dot(m.V.row(v).transpose()), -1.0, 1.0));
      if (exact < 0.1 || exact > std::acos(-1.0) - 0.1) continue;  // the source and its antipode are singular
      err += std::abs(d[v] - exact) / exact;
      worst = std::max(worst, std::abs(d[v] - exact));
      ++n;
    }
    err /= n;
    INFO("level " << level << " (" << m.V.rows() << " vertices): mean relative error " << err << ", worst absolute " << worst);
    // first order in the edge length (0.06 rad at level 4, 0.03 at level 5): measured 3.1% and 1.7%
    // mean, so bounds of 4% and 2%, and the error must shrink with the edge length
    CHECK(err < (level == 4 ? 0.04 : 0.02));
    CHECK(worst < (level == 4 ? 0.08 : 0.04));
    if (prev > 0) CHECK(err < 0.7 * prev);
    prev = err;
  }
  // from a vertex: zero there, symmetric between two vertices to the method's accuracy
  const mesh::TriMesh m = synth::icosphere(4);
  const mesh::HeatGeodesic hg(m);
  const Eigen::VectorXd d0 = hg.from_vertex(0), d1 = hg.from_vertex(1000);
  CHECK(std::abs(d0[0]) < 1e-12);
  CHECK(std::abs(d0[1000] - d1[0]) < 0.01 * d0[1000]);
  CHECK_THROWS(hg.from_point(-1, Vec3(1, 0, 0)));
}

// Closest point on a mesh: the hierarchy agrees with brute force.
#include "atlas/mesh/closest_point.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("closest points agree with brute force", "[mesh]") {
  const auto sm = synth::sample_mesh(synth::creature(), 2);
  const mesh::ClosestPoint cp(sm.mesh);
  const Points q = atlas::test::random_vectors(300, 11) * 1.5;
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    const Vec3 p = q.row(i).transpose();
    double best = 1e300;
    for (Eigen::Index f = 0; f < sm.mesh.F.rows(); ++f) {
      Vec3 b;
      const Vec3 c = mesh::closest_on_triangle(p, sm.mesh.V.row(sm.mesh.F(f, 0)), sm.mesh.V.row(sm.mesh.F(f, 1)),
                                               sm.mesh.V.row(sm.mesh.F(f, 2)), b);
      best = std::min(best, (c - p).norm());
    }
    const auto r = cp.query(p);
    CHECK(r.distance == Approx(best).margin(1e-12));
    CHECK(r.bary.minCoeff() >= -1e-12);
    CHECK(r.bary.sum() == Approx(1.0).margin(1e-12));
    const Vec3 rec = r.bary[0] * sm.mesh.V.row(sm.mesh.F(r.face, 0)) + r.bary[1] * sm.mesh.V.row(sm.mesh.F(r.face, 1)) +
                     r.bary[2] * sm.mesh.V.row(sm.mesh.F(r.face, 2));
    CHECK((rec - r.point).norm() < 1e-12);
  }
}

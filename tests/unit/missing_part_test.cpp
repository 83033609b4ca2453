// A missing part retracts along the geodesic: a creature against the same creature without its
// front-left leg, both parameterised from meshes onto the landmarks they share, registered and
// joined by path straightening. The area of the leg (the grid nodes that lie on it in A) must
// shrink monotonically along the path.
#include "atlas/geodesic/path_straightening.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/synth/shapes.h"
#include "param_pair.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("a missing leg retracts smoothly along the geodesic", "[geodesic][prepare]") {
  const sphere::Grid g(36, 72);
  synth::CreatureOptions oa, om;
  om.missing_leg = 0;
  const auto sa = synth::creature(oa), sm = synth::creature(om);
  const auto ma = synth::sample_mesh(sa, 4), mm = synth::sample_mesh(sm, 4);
  const std::vector<int> common = {ma.landmark_vertices[0], ma.landmark_vertices[1], ma.landmark_vertices[3],
                                   ma.landmark_vertices[4], ma.landmark_vertices[5]};
  const auto pp = test::parameterise_and_register(g, ma.mesh, common, mm.mesh, mm.landmark_vertices);
  const auto& pa = pp.a.param;
  REQUIRE(pa.distortion.flipped == 0);
  REQUIRE(pp.b.param.distortion.flipped == 0);
  const auto path = geodesic::straighten(g, pp.a.f, pp.reg.registered);
  // A's leg: grid nodes whose point of A lies on a face with a vertex in the leg's cap
  const Vec3 leg = sa.landmark_params.row(2).transpose().normalized();
  const param::SphericalMesh s(ma.mesh, pa.embedding);
  std::vector<char> part(g.size(), 0);
  for (int i = 0; i < g.size(); ++i) {
    Vec3 b;
    const int f = s.locate(g.points().row(i).transpose(), b);
    for (int k = 0; k < 3 && f >= 0; ++k) part[i] |= ma.on_sphere.row(ma.mesh.F(f, k)).dot(leg) > std::cos(0.45);
  }
  std::vector<double> area;
  for (const Points& f : path.path) {
    const Eigen::VectorXd a = qmap::area_factor(g, f);
    double p = 0, t = 0;
    for (int i = 0; i < g.size(); ++i) {
      t += a[i] * g.weights()[i];
      if (part[i]) p += a[i] * g.weights()[i];
    }
    area.push_back(p / t);
  }
  std::string list;
  for (double x : area) list += std::to_string(x) + " ";
  INFO("leg area along the path: " << list);
  // monotone to a small tolerance (1% of the start: the path is discretised into T = 8 steps and
  // the straightening perturbs each surface), and clearly smaller at the end (measured 0.70x here,
  // 0.56x on the default grid with finer meshes: bench/missing_parts)
  for (size_t k = 1; k < area.size(); ++k) CHECK(area[k] <= area[k - 1] + 0.01 * area[0]);
  CHECK(area.back() < 0.8 * area.front());
}

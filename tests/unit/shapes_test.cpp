// Synthetic shapes: valid closed genus-0 meshes, exact landmarks, consistent grid and mesh.
#include <cmath>

#include "atlas/mesh/mesh_check.h"
#include "atlas/qmap/surface.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("icosphere has the expected counts and is a clean sphere", "[synth]") {
  for (int k = 0; k <= 4; ++k) {
    const mesh::TriMesh m = synth::icosphere(k);
    CHECK(m.V.rows() == 10 * (1 << (2 * k)) + 2);
    CHECK(m.F.rows() == 20 * (1 << (2 * k)));
    CHECK(mesh::check_mesh(m).verdict == mesh::Verdict::Usable);
  }
}

TEST_CASE("every synthetic shape gives a usable mesh with landmarks at the right points", "[synth]") {
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {90, 0, 0, 0};
  bent.thickness = 0.7;
  for (const auto& shape : {synth::unit_sphere(), synth::ellipsoid(1, 0.6, 0.3), synth::star_shape({5, 0.2, 9}),
                            synth::creature(), synth::creature(bent)}) {
    INFO(shape.name);
    const synth::SyntheticMesh sm = synth::sample_mesh(shape, 4);
    const mesh::MeshReport r = mesh::check_mesh(sm.mesh);
    INFO(r.reason);
    CHECK(r.verdict == mesh::Verdict::Usable);
    REQUIRE(sm.landmark_vertices.size() == shape.landmark_names.size());
    const Points lm = shape.landmarks();
    for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) {
      CHECK((sm.mesh.V.row(sm.landmark_vertices[k]) - lm.row(k)).norm() < 1e-14);
      CHECK((sm.on_sphere.row(sm.landmark_vertices[k]) - shape.landmark_params.row(k)).norm() < 1e-14);
    }
  }
}

TEST_CASE("creature: grid and mesh sample one surface - limbs and landmarks as designed", "[synth]") {
  const sphere::Grid g;
  const auto c = synth::creature();
  const Points f = synth::sample_grid(g, c);
  REQUIRE(f.allFinite());
  const Eigen::VectorXd af = qmap::area_factor(g, f);
  CHECK(af.minCoeff() > 0);
  // the mesh (level 6, ~41k vertices) and the grid approximate the same area; the coarser of
  // the two (the grid across the thin limbs) limits the agreement to a few percent
  const auto sm = synth::sample_mesh(c, 6);
  const double mesh_area = mesh::face_areas(sm.mesh).sum();
  const double grid_area = qmap::surface_area(g, f);
  INFO("mesh area " << mesh_area << " grid area " << grid_area);
  CHECK(std::abs(grid_area / mesh_area - 1) < 0.03);
  // feet are below the body, the head in front, the tail behind
  const Points lm = c.landmarks();
  for (int k = 2; k < 6; ++k) CHECK(lm(k, 2) < -0.8);
  CHECK(lm(0, 0) > 1.0);
  CHECK(lm(1, 0) < -1.2);
  // with symmetric options the landmarks are mirror images under y -> -y
  synth::CreatureOptions sym;
  sym.leg_bend_deg = {20, 20, -10, -10};
  const Points s = synth::creature(sym).landmarks();
  for (auto [a, b] : synth::creature(sym).mirror_pairs) {
    CHECK(std::abs(s(a, 0) - s(b, 0)) < 1e-12);
    CHECK(std::abs(s(a, 1) + s(b, 1)) < 1e-12);
    CHECK(std::abs(s(a, 2) - s(b, 2)) < 1e-12);
  }
  // the parameters change the shape: a 90-degree knee moves the foot forward
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {90, 15, -15, -15};
  const Points lb = synth::creature(bent).landmarks();
  CHECK(lb(2, 0) - lm(2, 0) > 0.3);
  CHECK((lb.row(3) - lm.row(3)).norm() < 1e-12);
}

TEST_CASE("star shapes are seeded and deterministic", "[synth]") {
  const sphere::Grid g(24, 48);
  const Points a = synth::sample_grid(g, synth::star_shape({4, 0.15, 1}));
  const Points b = synth::sample_grid(g, synth::star_shape({4, 0.15, 1}));
  const Points c = synth::sample_grid(g, synth::star_shape({4, 0.15, 2}));
  CHECK((a - b).cwiseAbs().maxCoeff() == 0.0);
  CHECK((a - c).cwiseAbs().maxCoeff() > 0.01);
  CHECK(a.rowwise().norm().minCoeff() >= 0.3);
}

TEST_CASE("a creature can miss a leg", "[synth]") {
  synth::CreatureOptions o;
  o.missing_leg = 0;
  const auto s = synth::creature(o), full = synth::creature();
  REQUIRE(s.landmark_params.rows() == 5);
  REQUIRE(s.landmark_names.size() == 5);
  CHECK(s.landmark_names[2] == "front_right_foot");
  REQUIRE(s.mirror_pairs.size() == 1);
  CHECK(s.mirror_pairs[0] == std::pair<int, int>{3, 4});
  // where the leg was, the surface is the body ellipsoid: no point reaches below the body there
  const Vec3 leg = full.landmark_params.row(2).transpose().normalized();
  CHECK(full.f(leg).z() < -0.6);   // the intact foot is far below the body (semi-axis 0.38)
  CHECK(s.f(leg).z() > -0.39);     // the capped place is on the body
  o.missing_leg = 4;
  CHECK_THROWS(synth::creature(o));
}

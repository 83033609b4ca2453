// Spherical embedding: closed forms (a sphere maps to itself up to rotation, at the energy's
// lower bound), bounded distortion on an ellipsoid, no flipped triangle and good resampling
// fidelity on a shape with thin limbs, and clear refusals.
#include <cmath>

#include <Eigen/Geometry>

#include "atlas/core/error.h"
#include "atlas/param/param_quality.h"
#include "atlas/param/spherical_embedding.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("the spherical triangle area is exact", "[param]") {
  // one octant: a quarter of a hemisphere, pi/2
  CHECK(param::spherical_triangle_area(Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()) == Approx(std::acos(-1.0) / 2).epsilon(1e-14));
  CHECK(param::spherical_triangle_area(Vec3::UnitY(), Vec3::UnitX(), Vec3::UnitZ()) == Approx(-std::acos(-1.0) / 2).epsilon(1e-14));
}

TEST_CASE("a sphere mesh embeds onto itself up to a rotation", "[param]") {
  mesh::TriMesh m = synth::icosphere(3);  // 642 vertices on the unit sphere
  m.V *= 2.5;                             // the scale must not matter
  param::EmbedStats st;
  const Points u = param::embed_on_sphere(m, {}, &st);
  const Points s = m.V / 2.5;
  const Rotation R = qmap::optimal_rotation(u, s);
  const Points rs = qmap::rotate(R, s);
  double worst = 0;
  for (Eigen::Index v = 0; v < u.rows(); ++v) worst = std::max(worst, std::acos(std::min(1.0, u.row(v).dot(rs.row(v)))));
  const auto d = param::area_distortion(m, u);
  INFO("max angle to the rotated mesh " << worst << " rad, mean |log area ratio| " << d.mean_abs_log << ", energy "
                                        << st.energy);
  CHECK(d.flipped == 0);
  // the mesh itself is the energy's minimiser (every triangle an isometric copy, up to the global
  // scale): E / area = 2^(1 + theta) = 8. The relaxation stops after a fixed number of sweeps, so
  // allow 1e-3 relative; the angle (2e-3 rad, a seventieth of the 0.14 rad edge; measured 3.5e-4)
  // and the distortion (measured 5.9e-4) bounds follow from the same stopping point.
  CHECK(st.energy == Approx(8.0).epsilon(1e-3));
  CHECK(worst < 2e-3);
  CHECK(d.mean_abs_log < 5e-3);
}

TEST_CASE("an ellipsoid embeds with bounded area distortion", "[param]") {
  const auto sm = synth::sample_mesh(synth::ellipsoid(1.0, 0.7, 0.4), 4);
  const Points u = param::embed_on_sphere(sm.mesh);
  const auto d = param::area_distortion(sm.mesh, u);
  INFO("mean |log| " << d.mean_abs_log << ", log ratio in [" << d.min_log << ", " << d.max_log << "]");
  CHECK(d.flipped == 0);
  // an equiareal map exists (mean 0); the energy also weighs angles, so some distortion remains.
  // Bounds: the area ratio stays within a factor e^1 everywhere and 0.15 on average (measured
  // 0.087 and [-0.26, 0.16]).
  CHECK(d.mean_abs_log < 0.15);
  CHECK(d.min_log > -1.0);
  CHECK(d.max_log < 1.0);
}

TEST_CASE("a creature with thin limbs embeds without flips and resamples faithfully", "[param]") {
  const auto sm = synth::sample_mesh(synth::creature(), 5);  // 10k vertices
  param::EmbedStats st;
  const Points u = param::embed_on_sphere(sm.mesh, {}, &st);
  const auto d = param::area_distortion(sm.mesh, u);
  const param::SphericalMesh m(sm.mesh, u);
  const auto fi = param::resampling_fidelity(m, sphere::Grid());
  INFO("distortion mean " << d.mean_abs_log << " p5 " << d.p5 << " p95 " << d.p95 << "; fidelity mean " << fi.mean
                          << " p95 " << fi.p95 << "; " << st.seconds_simplify + st.seconds_refine << " s");
  CHECK(d.flipped == 0);
  CHECK(m.flipped_triangles() == 0);
  // the acceptance levels for real meshes: mean <= 0.5, two-sided fidelity mean <= 0.5%
  // and p95 <= 2% of the diagonal at the default grid
  CHECK(d.mean_abs_log < 0.5);
  CHECK(fi.mean < 5e-3);
  CHECK(fi.p95 < 2e-2);
  // grid nodes are points of the mesh: only round-off separates them from it
  CHECK(fi.grid_to_mesh_mean < 1e-9);
  // the same input gives the same embedding, bit for bit
  CHECK((param::embed_on_sphere(sm.mesh) - u).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("relaxation keeps fixed vertices and orientation", "[param]") {
  const auto sm = synth::sample_mesh(synth::ellipsoid(1.0, 0.8, 0.6), 3);
  Points u = sm.on_sphere;  // a valid (not equiareal) start
  const double e0 = param::embedding_energy(sm.mesh, u);
  const std::vector<int> fixed = {0, 7, 100};
  const Points before = u;
  param::relax_embedding(sm.mesh, u, fixed, 5);
  for (int v : fixed) CHECK((u.row(v) - before.row(v)).norm() == 0.0);
  CHECK(param::area_distortion(sm.mesh, u).flipped == 0);
  CHECK(param::embedding_energy(sm.mesh, u) < e0);
}

TEST_CASE("the pull of relax_towards carries an embedding onto a turned copy of itself, tipping no face", "[param]") {
  // the icosphere's own vertices are the energy's minimiser (above), and the energy is invariant
  // under rotations, so a turned copy R u of them minimises the energy plus the pull towards it:
  // the sweeps must carry u there. Measured: the mean chord to R u falls from 0.31 to 1.1e-5 in 150
  // sweeps; the bound 1e-3 is a hundred-and-fortieth of the 0.14 rad edge, ninety times the measured figure
  mesh::TriMesh m = synth::icosphere(3);
  m.V *= 2.5;
  const Points u0 = m.V.rowwise().normalized();
  const Rotation R(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix());
  const Points turned = (u0 * R.transpose()).eval();
  auto mean_chord = [](const Points& a, const Points& b) { return (a - b).rowwise().norm().mean(); };
  Points u = u0;
  int calls = 0;
  const auto to_turned = [&](const Points&, Points& t) {
    t = turned;
    return ++calls <= 150;
  };
  const int fixed_vertex = 5;
  const double before = mean_chord(u, turned);
  {
    Points v = u0;  // a held vertex stays where it is, whatever its target
    param::relax_towards(m, v, {fixed_vertex}, 20, 4.0, to_turned);
    CHECK((v.row(fixed_vertex) - u0.row(fixed_vertex)).norm() == 0.0);
    CHECK(param::area_distortion(m, v).flipped == 0);
  }
  calls = 0;
  const int sweeps = param::relax_towards(m, u, {}, 400, 4.0, to_turned);
  const double after = mean_chord(u, turned);
  INFO("mean chord to the turned copy " << before << " -> " << after << " in " << sweeps << " sweeps");
  CHECK(sweeps == 150);  // the update's false stops them
  CHECK(param::area_distortion(m, u).flipped == 0);
  CHECK(before > 0.25);
  CHECK(after < 1e-3);
  // targets that are no embedding at all (the mirror image reverses orientation): approached only
  // as far as the barrier allows; no face tips over
  Points w = u0;
  param::relax_towards(m, w, {}, 30, 4.0, [&](const Points& cur, Points& t) {
    t = cur;
    t.col(1) *= -1;
    return true;
  });
  CHECK(param::area_distortion(m, w).flipped == 0);
  CHECK(std::isfinite(param::embedding_energy(m, w)));
  CHECK_THROWS_AS(param::relax_towards(m, w, {}, -1, 4.0, to_turned), InvalidArgument);
  CHECK_THROWS_AS(param::relax_towards(m, w, {}, 1, std::nan(""), to_turned), InvalidArgument);
  CHECK_THROWS_AS(param::relax_towards(m, w, {}, 1, 4.0,
                                       [](const Points&, Points& t) {
                                         t = Points::Zero(10, 3);
                                         return true;
                                       }),
                  InvalidArgument);
  CHECK_THROWS_AS(param::relax_towards(m, w, {static_cast<int>(m.V.rows())}, 1, 4.0, to_turned), InvalidArgument);
  CHECK_THROWS_AS(param::relax_towards(m, w, {}, 1, 4.0, to_turned, std::nan("")), InvalidArgument);
  Points few = w.topRows(10);
  CHECK_THROWS_AS(param::relax_towards(m, few, {}, 1, 4.0, to_turned), InvalidArgument);
}

TEST_CASE("meshes that are not spheres are refused", "[param]") {
  mesh::TriMesh two = synth::icosphere(1);
  const Eigen::Index nv = two.V.rows(), nf = two.F.rows();
  two.V.conservativeResize(2 * nv, 3);
  two.V.bottomRows(nv) = two.V.topRows(nv).array() + 3.0;
  two.F.conservativeResize(2 * nf, 3);
  two.F.bottomRows(nf) = two.F.topRows(nf).array() + static_cast<int>(nv);
  CHECK_THROWS_AS(param::embed_on_sphere(two), InvalidArgument);  // two spheres: chi = 4
  mesh::TriMesh open = synth::icosphere(1);
  open.F.conservativeResize(open.F.rows() - 1, 3);  // a hole
  CHECK_THROWS_AS(param::embed_on_sphere(open), InvalidArgument);
}

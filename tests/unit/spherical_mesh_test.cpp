// Spherical meshes as surface sources: exact at vertices, close to the closed form in between,
// linear-time resampling, and usable as the registration source.
#include <chrono>

#include "atlas/param/spherical_mesh.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("a spherical mesh evaluates its vertices exactly and its faces linearly", "[param]") {
  const auto shape = synth::creature();
  const auto sm = synth::sample_mesh(shape, 5);
  const param::SphericalMesh m(sm.mesh, sm.on_sphere);
  CHECK(m.flipped_triangles() == 0);
  const Points at_vertices = m.evaluate(sm.on_sphere);
  CHECK((at_vertices - sm.mesh.V).cwiseAbs().maxCoeff() < 1e-12);
  // the grid resampling approximates the closed-form surface to the mesh's linear-interpolation
  // error (edge length^2 x curvature): bounded by 1% of the bounding-box diagonal, shrinking 4x
  // per subdivision level
  const sphere::Grid g;
  const Points exact = synth::sample_grid(g, shape);
  double prev = 0;
  for (int level : {4, 5, 6}) {
    const auto mk = synth::sample_mesh(shape, level);
    const param::SphericalMesh ml(mk.mesh, mk.on_sphere);
    const auto t0 = std::chrono::steady_clock::now();
    const Points f = ml.resample(g);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double err = (f - exact).rowwise().norm().mean() / mesh::bbox_diagonal(mk.mesh);
    INFO("level " << level << " (" << mk.mesh.V.rows() << " vertices): mean error " << err << " of the diagonal, "
                  << ms << " ms");
    CHECK(err < 1e-2);
    if (prev > 0) CHECK(prev / err > 2.5);
    prev = err;
  }
}

TEST_CASE("a mesh source registers onto the grid surface of the same shape", "[param][registration]") {
  const sphere::Grid g;
  const auto shape = synth::creature();
  qmap::Normalisation nz;
  const Points f1 = qmap::normalise(g, synth::sample_grid(g, shape), &nz);
  auto sm = synth::sample_mesh(shape, 6);
  sm.mesh.V = nz.apply(sm.mesh.V);
  const param::SphericalMesh m(sm.mesh, sm.on_sphere);
  const sphere::SurfaceSource& src = m;
  registration::RegistrationOptions o;
  o.rotation_search = false;
  const auto r = registration::register_surfaces(g, f1, src, Points(), Points(), o);
  INFO("E " << r.initial_energy << " -> " << r.final_energy);
  CHECK(r.final_energy <= r.initial_energy);
  CHECK(r.final_energy < 1e-3);
  CHECK((r.rotation - Rotation::Identity()).cwiseAbs().maxCoeff() < 1e-2);
}

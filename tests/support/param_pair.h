#pragma once
// Shared by tests that parameterise two meshes onto one landmark layout and register them:
// A defines the layout, B is sent to it, then B's grid surface is registered onto A's.
#include <vector>

#include "atlas/param/parameterise_shape.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"

namespace atlas::test {

struct ParamPair {
  param::ParamResult a, b;
  Points fa, fb;  ///< normalised grid surfaces
  registration::RegistrationResult reg;  ///< B onto A
};

inline ParamPair parameterise_and_register(const sphere::Grid& g, const mesh::TriMesh& ma, const std::vector<int>& la,
                                           const mesh::TriMesh& mb, const std::vector<int>& lb) {
  ParamPair p;
  p.a = param::parameterise_shape(ma, la, std::nullopt, g);
  p.b = param::parameterise_shape(mb, lb, p.a.targets, g);
  p.fa = qmap::normalise(g, p.a.samples);
  p.fb = qmap::normalise(g, p.b.samples);
  const sphere::GridSurfaceSource src(g, p.fb);
  p.reg = registration::register_surfaces(g, p.fa, src, p.a.targets, Points(), {});
  return p;
}

}  // namespace atlas::test

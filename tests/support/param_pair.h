#pragma once
// Shared by tests that parameterise two meshes onto one landmark layout and register them:
// A defines the layout, B is sent to it, then B's grid surface is registered onto A's.
#include <vector>

#include "atlas/pipeline/prepared_shape.h"
#include "atlas/registration/register_surfaces.h"

namespace atlas::test {

struct ParamPair {
  pipeline::PreparedShape a, b;
  registration::RegistrationResult reg;  ///< B onto A
};

inline ParamPair parameterise_and_register(const sphere::Grid& g, const mesh::TriMesh& ma, const std::vector<int>& la,
                                           const mesh::TriMesh& mb, const std::vector<int>& lb) {
  ParamPair p;
  p.a = pipeline::prepare_shape(ma, la, std::nullopt, g);
  p.b = pipeline::prepare_shape(mb, lb, p.a.param.targets, g);
  const sphere::GridSurfaceSource src(g, p.b.f);
  p.reg = registration::register_surfaces(g, p.a.f, src, p.a.param.targets, Points(), {});
  return p;
}

}  // namespace atlas::test

#include "atlas/shape_space/log_map.h"

#include "atlas/core/error.h"

namespace atlas::shape_space {

geodesic::PathOptions LogOptions::tight_path() {
  geodesic::PathOptions p;
  for (auto& level : p.levels) level.max_iterations = 400;
  p.levels.back().max_iterations = 1500;
  // the last level without the time preconditioner: exp(log(f)) = f needs the path's minimum
  // to be one the shooting reproduces, and on cat1-cat2 (unlandmarked) the preconditioned
  // descent ends in a local minimum 0.27% higher in E whose exp misses f by 3.5e-3 of d, the
  // plain one (from the same coarse levels) in one it misses by 5e-6
  p.levels.back().precondition = false;
  p.rel_tol = 1e-12;
  return p;
}

LogResult log_map(const PreShape& mu, const PreShape& f, const LogOptions& o, const Points& initial_gamma) {
  const sphere::Grid& g = mu.grid();
  ATLAS_REQUIRE(f.grid() == g, "log_map: the two pre-shapes are on different grids");
  ATLAS_REQUIRE(f.landmarks().rows() == mu.landmarks().rows() &&
                    (f.landmarks().rows() == 0 || (f.landmarks() - mu.landmarks()).cwiseAbs().maxCoeff() < 1e-12),
                "log_map: the two pre-shapes have different landmark positions (use one standard layout)");
  ATLAS_REQUIRE(!o.registration.features.active(),
                "log_map: the registration's feature term is for one registration (atlas register), not for log maps");
  LogResult r;
  if (o.register_shapes) {
    r.registration = registration::register_surfaces(g, mu.surface(), f.source(), mu.landmarks(), initial_gamma, o.registration);
    r.registered = r.registration.registered;
  } else {
    r.registered = f.surface();
  }
  r.path = geodesic::straighten(g, mu.surface(), r.registered, o.path);
  r.registered = r.path.path.back();  // the path's end (normalised again in the pre-shape space)
  r.distance = r.path.length;
  r.v = r.path.shoot_a;
  return r;
}

}  // namespace atlas::shape_space

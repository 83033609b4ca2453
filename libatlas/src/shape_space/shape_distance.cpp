#include "atlas/shape_space/shape_distance.h"

#include <algorithm>

namespace atlas::shape_space {

DistanceResult shape_distance(const sphere::Grid& grid, const Points& f1, const Points& f2, const DistanceOptions& o) {
  DistanceResult r;
  const sphere::GridSurfaceSource s2(grid, f2);
  r.registration = registration::register_surfaces(grid, f1, s2, o.landmarks, Points(), o.registration);
  if (o.symmetric) {
    const sphere::GridSurfaceSource s1(grid, f1);
    registration::RegistrationResult back = registration::register_surfaces(grid, f2, s1, o.landmarks, Points(), o.registration);
    // decide by the geodesic length itself, estimated by the path's levels before the last, on
    // their (coarse) grids; the registration energy, a chord, can rank the directions the other way
    geodesic::PathOptions quick = o.path;
    if (quick.levels.size() > 1) quick.levels.pop_back();
    const double ahead = geodesic::straighten_length(grid, f1, r.registration.registered, quick);
    const double behind = geodesic::straighten_length(grid, f2, back.registered, quick);
    r.reverse_energy = back.final_energy;
    if (behind < ahead) {
      r.reverse_energy = r.registration.final_energy;
      r.registration = std::move(back);
      r.flipped = true;
    }
  }
  r.path = r.flipped ? geodesic::straighten(grid, f2, r.registration.registered, o.path)
                     : geodesic::straighten(grid, f1, r.registration.registered, o.path);
  r.distance = r.path.length;
  return r;
}

}  // namespace atlas::shape_space

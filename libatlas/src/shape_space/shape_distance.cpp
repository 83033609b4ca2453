#include "atlas/shape_space/shape_distance.h"

#include <algorithm>
#include <chrono>

#include "atlas/core/error.h"
#include "atlas/sphere/surface_source.h"

namespace atlas::shape_space {

registration::RegistrationResult register_for_distance(const sphere::Grid& grid, const Points& fixed, const Points& moving,
                                                       const DistanceOptions& o) {
  // a feature term belongs to one ordered pair (its targets are the fixed shape's, its sources the
  // moving one's); a distance registers both ways and is the q-map one
  ATLAS_REQUIRE(!o.registration.features.active(),
                "shape distance: the registration's feature term is for one registration (atlas register), not for distances");
  const sphere::GridSurfaceSource source(grid, moving);
  return registration::register_surfaces(grid, fixed, source, o.landmarks, Points(), o.registration);
}

DistanceResult finish_distance(const sphere::Grid& grid, const Points& f1, const Points& f2,
                               registration::RegistrationResult forward, registration::RegistrationResult backward,
                               const DistanceOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  ATLAS_REQUIRE(o.choice_iterations >= 0, "shape distance: choice_iterations must be >= 0");
  DistanceResult r;
  r.registration_seconds = forward.seconds + (o.symmetric ? backward.seconds : 0.0);
  r.reverse_registration_seconds = o.symmetric ? backward.seconds : 0.0;
  r.registration = std::move(forward);
  // keep the reverse registration when its path is the shorter one
  auto choose = [&](bool reverse) {
    r.reverse_energy = backward.final_energy;
    if (reverse) {
      r.reverse_energy = r.registration.final_energy;
      r.reverse_registration_seconds = r.registration.seconds;
      r.registration = std::move(backward);
      r.flipped = true;
    }
    r.choice_seconds = std::chrono::duration<double>(clock::now() - t0).count();
  };
  if (o.symmetric && o.path.levels.size() > 1) {
    // decide by the geodesic length itself, estimated by the path's levels before the last, on
    // their (coarse) grids; the registration energy, a chord, can rank the directions the other
    // way. The chosen direction's path then goes on from there: only its last level is left.
    geodesic::PartialPath ahead = geodesic::straighten_partial(grid, f1, r.registration.registered, o.path);
    geodesic::PartialPath behind = geodesic::straighten_partial(grid, f2, backward.registered, o.path);
    if (o.choice_iterations > 0) {
      // the coarse levels' lengths rank the directions the other way on about a fifth of real
      // pairs (by up to 7% of the distance); a few iterations on the full grid rank them far better
      ahead = geodesic::advance_partial(grid, f1, r.registration.registered, o.path, ahead, o.choice_iterations);
      behind = geodesic::advance_partial(grid, f2, backward.registered, o.path, behind, o.choice_iterations);
    }
    r.choice_length = ahead.length;
    r.reverse_choice_length = behind.length;
    choose(behind.length < ahead.length);
    r.path = r.flipped ? geodesic::straighten_from(grid, f2, r.registration.registered, o.path, behind)
                       : geodesic::straighten_from(grid, f1, r.registration.registered, o.path, ahead);
  } else if (o.symmetric) {  // one level: nothing to go on from; choose by the whole paths
    geodesic::PathResult a = geodesic::straighten(grid, f1, r.registration.registered, o.path);
    geodesic::PathResult b = geodesic::straighten(grid, f2, backward.registered, o.path);
    r.choice_length = a.length;
    r.reverse_choice_length = b.length;
    choose(b.length < a.length);
    r.path = r.flipped ? std::move(b) : std::move(a);
    r.choice_seconds -= r.path.seconds;  // the kept path is the path's time, the other the choice's
  } else {
    r.path = geodesic::straighten(grid, f1, r.registration.registered, o.path);
  }
  r.distance = r.path.length;
  r.seconds = r.registration_seconds + std::chrono::duration<double>(clock::now() - t0).count();
  return r;
}

DistanceResult shape_distance(const sphere::Grid& grid, const Points& f1, const Points& f2, const DistanceOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  registration::RegistrationResult forward = register_for_distance(grid, f1, f2, o);
  registration::RegistrationResult backward;
  if (o.symmetric) backward = register_for_distance(grid, f2, f1, o);
  DistanceResult r = finish_distance(grid, f1, f2, std::move(forward), std::move(backward), o);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace atlas::shape_space

#pragma once
/// Landmark flow: a diffeomorphism of S^2 that carries any n distinct points exactly onto any n
/// other distinct points (the robust landmark placement of docs/parameterisation.md).
///
/// The landmarks move one at a time along great-circle arcs ("legs"). While landmark a moves on a
/// leg about the unit axis w, a step of size h turns every point x about w by the angle
///     h psi(|x - c| / R),   psi(s) = (1 - s)^4 (4 s + 1) on [0, 1), 0 beyond
/// (Wendland's C^2 bump, psi(0) = 1), c the landmark's current position: the landmark turns by
/// exactly h along its arc, its neighbourhood almost rigidly with it, and nothing beyond chord R
/// moves. A leg is planned with clearance R (no other landmark within R of the arc), so the other
/// landmarks stay fixed. The field is psi(|x - c| / R) (w x x).
///
/// Why each step is a diffeomorphism: in coordinates (longitude about w, latitude) a step only
/// shifts longitudes, by h psi; its Jacobian determinant (area ratio) is 1 + d(h psi)/d(longitude)
/// >= 1 - 2.11 h / R (|psi'| <= 2.11, |d r / d longitude| <= 1), so for h <= max_flow_step(R) =
/// R / 4.22 it is >= 1/2: every latitude circle is mapped onto itself monotonically, and the step
/// is a C^2 diffeomorphism. The flow (the composition of the steps) is then one as well.
/// The steps compress what lies ahead of the landmark and stretch what lies behind it; on a mesh,
/// the relaxation that follows (param/spherical_embedding.h) spreads that out again.
///
/// Legs (plan_landmark_flow): a landmark whose straight arc to its target has enough clearance
/// goes straight; otherwise it goes through one waypoint (the best of a Fibonacci set, by
/// clearance) or, when every remaining target is held by another landmark (a permutation), first
/// to a free waypoint. A finite set of points never disconnects S^2, so such paths exist for any
/// distinct start and target sets.
#include <vector>

#include "atlas/core/types.h"

namespace atlas::sphere {

struct FlowOptions {
  double max_radius = 1.0;      ///< largest support radius R of the field (chord; 1 = 60 degrees)
  double step_fraction = 1.0;   ///< step as a fraction of max_flow_step(R) (at most 1)
  int waypoints = 1500;         ///< candidate waypoints (a Fibonacci sphere) for legs around landmarks
};

/// One leg: landmark `landmark` turns by `angle` (radians, in (0, pi)) about the unit `axis`, from
/// `from` to `to`, moving the points within chord `radius` of it by the field above.
struct FlowLeg {
  int landmark = -1;
  Vec3 from = Vec3::Zero(), to = Vec3::Zero(), axis = Vec3::Zero();
  double angle = 0, radius = 0;
};

/// The legs carrying from[k] onto to[k] (n x 3 unit vectors each), in order; the last leg of each
/// landmark ends exactly at its target. Cost O(n^2 x waypoints) at worst; microseconds for n <= 10
/// when straight arcs suffice.
/// @throws InvalidArgument (sizes, non-unit rows, two rows of `from` or of `to` closer than 1e-9).
std::vector<FlowLeg> plan_landmark_flow(const Points& from, const Points& to, const FlowOptions& opts = {});

/// Wendland's bump psi(s) = (1 - s)^4 (4 s + 1) on [0, 1), 0 beyond.
double flow_profile(double s);
/// The field v(x) above for a landmark at `centre` moving about the unit `axis`.
Vec3 flow_velocity(const Vec3& x, const Vec3& centre, const Vec3& axis, double radius);
/// The largest step h for support radius R with area ratio >= 1/2: R / 4.22.
double max_flow_step(double radius);
/// One step: x turned about axis by h psi(|x - centre| / R) (centre turns by exactly h).
Vec3 flow_step(const Vec3& x, const Vec3& centre, const Vec3& axis, double h, double radius);
/// x turned about the unit `axis` by `angle` (Rodrigues).
Vec3 rotate_about(const Vec3& x, const Vec3& axis, double angle);

/// The whole flow applied to `points` (#P x 3 unit vectors): the rows equal to from[k] end exactly
/// at to[k]; the map is a diffeomorphism of S^2 (see above). Cost O(#P x total steps).
/// @throws as plan_landmark_flow.
Points landmark_flow(const Points& points, const Points& from, const Points& to, const FlowOptions& opts = {});

}  // namespace atlas::sphere

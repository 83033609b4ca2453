#pragma once
/// The elastic shape distance: registration of f2 onto f1, then the length of the geodesic between
/// f1 and the registered f2 (geodesic/path_straightening.h).
#include "atlas/geodesic/path_straightening.h"
#include "atlas/registration/register_surfaces.h"

namespace atlas::shape_space {

struct DistanceOptions {
  registration::RegistrationOptions registration = registration::minimising_options();  ///< slides on the floor
  geodesic::PathOptions path;
  Points landmarks;  ///< standard landmark positions (grid nodes), empty = none; both surfaces carry
                     ///< their landmarks there
  /// Register both ways (f2 onto f1 and f1 onto f2) and keep the direction whose geodesic is
  /// shorter [true]. The distance is an infimum over the group, so this is a better approximation
  /// of it, and d(a, b) = d(b, a) exactly. false: f2 onto f1 only (half the cost).
  bool symmetric = true;
  /// Symmetric mode: how the shorter direction is told. Both directions' paths run the levels
  /// before the last (on the coarse grid) and then this many L-BFGS iterations of the last level
  /// (on the full grid); the shorter path there is kept and finished [4]. 0: choose on the coarse
  /// levels' lengths alone, which rank the two directions the other way on about a fifth of
  /// real pairs (docs/geodesics.md, "Choosing the direction"). Cost: about 2 x this many
  /// iterations of the last level, less the kept direction's, which go on.
  int choice_iterations = 4;
};

struct DistanceResult {
  double distance = 0;                       ///< geodesic length
  registration::RegistrationResult registration;  ///< of the direction used
  bool flipped = false;  ///< true: f1 was registered onto f2 (the path then runs f2 -> registered f1)
  geodesic::PathResult path;
  double reverse_energy = 0;  ///< registration energy of the other direction (symmetric mode)
  /// Wall times, s: they add up to `seconds` (up to the bookkeeping between the stages).
  double registration_seconds = 0;          ///< both registrations (one in the one-way mode)
  double reverse_registration_seconds = 0;  ///< of those, the direction not kept (symmetric mode)
  double choice_seconds = 0;  ///< both directions' paths up to the choice (symmetric mode)
  /// Symmetric mode: the two directions' path lengths the choice compared (forward: f2 registered
  /// onto f1; after the coarse levels and DistanceOptions::choice_iterations of the last).
  double choice_length = 0, reverse_choice_length = 0;
  double seconds = 0;         ///< the whole distance: registrations + choice + path.seconds
};

/// d(f1, f2) for two grid surfaces (#N x 3 each, normalised, on `grid`). Cost: one or two
/// registrations plus one path straightening.
DistanceResult shape_distance(const sphere::Grid& grid, const Points& f1, const Points& f2, const DistanceOptions& opts = {});

/// The registration stage of shape_distance: `moving` registered onto `fixed` (rotation and
/// landmark-preserving re-parameterisation, from the identity, opts.registration, opts.landmarks).
registration::RegistrationResult register_for_distance(const sphere::Grid& grid, const Points& fixed, const Points& moving,
                                                       const DistanceOptions& opts);

/// The geodesic stage of shape_distance, from its registrations: `forward` = f2 registered onto
/// f1, `backward` = f1 registered onto f2 (used in the symmetric mode only: the direction whose
/// path is shorter after the choice's iterations is kept). shape_distance(g, f1, f2, o) is exactly
/// finish_distance(g, f1, f2, register_for_distance(g, f1, f2, o), register_for_distance(g, f2, f1, o), o),
/// so a caller can run the stages apart (e.g. bound every candidate first, docs/statistics.md).
DistanceResult finish_distance(const sphere::Grid& grid, const Points& f1, const Points& f2,
                               registration::RegistrationResult forward, registration::RegistrationResult backward,
                               const DistanceOptions& opts);

}  // namespace atlas::shape_space

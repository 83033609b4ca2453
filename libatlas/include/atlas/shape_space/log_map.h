#pragma once
/// The logarithm map of the shape space at a pre-shape mu: register f onto mu (rotation and
/// landmark-preserving re-parameterisation, registration/register_surfaces.h), straighten the path
/// from mu to the registered f (geodesic/path_straightening.h), and read the shooting vector at mu
/// off the path: v = T (F_1 - F_0), scaled so that ||v||_mu = the path's length = the distance.
/// exp_map(mu, v) (shape_space/exp_map.h, with ExpOptions::matching(opts.path)) shoots back along
/// the same discrete geodesic, so exp(log(f)) is the registered f up to how far the straightening
/// converged; LogOptions' default straightening is therefore tighter than shape_distance's.
#include "atlas/geodesic/path_straightening.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/shape_space/pre_shape.h"

namespace atlas::shape_space {

struct LogOptions {
  registration::RegistrationOptions registration = registration::minimising_options();  ///< slides on the floor
  /// The straightening: the default levels with up to 400 L-BFGS iterations on the coarse ones
  /// and 1500 on the last, a level stopping at a 1e-12 relative change of the length over 5
  /// iterations, the last level without the time preconditioner (PathLevel::precondition; its
  /// minimum is then the one the exp map's shooting reproduces, measured on cat1-cat2)
  /// (measured: the shot path then returns to the registered f to ~1e-4 of the distance on
  /// smooth pairs, docs/shape-space.md; the shooting vector, a first difference, needs E much
  /// tighter than the length does).
  geodesic::PathOptions path = tight_path();
  /// false: f is taken as already registered to mu (gamma = identity, no rotation).
  bool register_shapes = true;

  static geodesic::PathOptions tight_path();
};

struct LogResult {
  Points v;             ///< #N x 3 tangent vector at mu, ||v||_mu = distance
  double distance = 0;  ///< length of the straightened path
  registration::RegistrationResult registration;  ///< f onto mu (empty gamma when not registered)
  Points registered;    ///< where the geodesic ends: O (f o gamma), or f itself (normalised again
                        ///< in the pre-shape space: resampling moves area and centroid slightly)
  geodesic::PathResult path;
};

/// log_mu(f). Both pre-shapes must be on the same grid with the same landmark positions.
/// @param initial_gamma  #N x 3 starting map of the registration (e.g. the previous iteration's
///                       gamma in a Karcher mean), empty = identity
/// @throws InvalidArgument (grids or landmarks differ, bad options), NumericalError (as the
///         registration and the straightening).
LogResult log_map(const PreShape& mu, const PreShape& f, const LogOptions& opts = {}, const Points& initial_gamma = Points());

}  // namespace atlas::shape_space

#pragma once
/// Initial landmark registration (Kurtek et al. 2013, sec. 2.1): a diffeomorphism of S^2 built as
/// K small steps, each the exponential map of a kernel-interpolated tangent field, that carries
/// n points exactly (to round-off, then set exactly) onto n others along great circles.
#include "atlas/sphere/grid.h"

namespace atlas::sphere {

struct WarpOptions {
  int steps = 16;        ///< K, doubled (up to 3 times) when a step folds the map
  double sigma = 0.0;    ///< Gaussian kernel width in chordal distance; 0 = automatic:
                         ///< 0.5 x the smallest distance between landmarks, clamped to [0.15, 0.6]
};

struct WarpResult {
  Points points;          ///< the moved points (#P x 3)
  int steps = 0;          ///< K actually used
  double min_jacobian = 1;  ///< for grid maps: smallest cell area ratio (> 0: no fold)
};

/// Move `points` by the warp that sends from[k] to to[k] (n x 3 unit vectors each).
/// The rows of `points` equal to from[k] end exactly at to[k]. No fold check (see warp_grid_map).
/// @throws InvalidArgument (sizes, coincident landmarks), NumericalError (singular kernel system).
Points landmark_warp(const Points& points, const Points& from, const Points& to, const WarpOptions& opts = {});

/// The warp applied to the nodes of a grid: G(s) with G(from[k]) = to[k] (from = grid nodes),
/// refined (K doubled) until no cell folds. Used as the initial re-parameterisation of a grid
/// surface whose landmarks sit at `to`, so that f o G has them at the standard positions `from`.
WarpResult warp_grid_map(const sphere::Grid& grid, const Points& from, const Points& to, const WarpOptions& opts = {});

}  // namespace atlas::sphere

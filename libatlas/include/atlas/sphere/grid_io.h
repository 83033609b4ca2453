#pragma once
/// Text files of grid surfaces f: S^2 -> R^3 on a sphere::Grid.
///
/// Format: `#` comment lines, then a line `n_theta n_phi`, then n_theta * n_phi lines `x y z`
/// in node order (k = i * n_phi + j), written with 17 significant digits (bit-exact round trip).
#include <string>

#include "atlas/sphere/grid.h"

namespace atlas::sphere {

struct GridSurface {
  Grid grid;
  Points f;  ///< #N x 3
};

/// @throws IoError naming the file and line (bad header, odd n_phi, truncated, NaN values).
GridSurface read_grid_surface(const std::string& path);
/// Atomic write. @throws IoError, InvalidArgument (size mismatch).
void write_grid_surface(const std::string& path, const Grid& grid, const Points& f,
                        const std::string& comment = "");

/// A surface sampled on a pole-including grid (the elasticMetrics / Kurtek MATLAB layout):
/// polar angle theta_i = pi i / (n_polar - 1), i = 0..n_polar-1 (rows 0 and n_polar-1 are the
/// poles, every sample of a pole row is the same point), azimuth phi_j = 2 pi j / (n_az - 1),
/// j = 0..n_az-1 (column n_az-1 repeats column 0). Sample index i * n_az + j.
struct PoleGrid {
  int n_polar = 0, n_azimuth = 0;
  Points f;  ///< (n_polar * n_azimuth) x 3
  /// Direction on S^2 (our convention, docs/conventions.md) of sample index k.
  Vec3 direction(int k) const;
};

/// Read a pole-including grid text file: `#` comments, a line `n_polar n_azimuth` (n_azimuth
/// odd: the repeated seam column), then one `x y z` line per sample. @throws IoError.
PoleGrid read_pole_grid(const std::string& path);

/// Resample onto a sphere::Grid by bilinear interpolation in (theta, phi) of the pole grid
/// (its pole rows are real samples, so no ghost rows are needed). #N x 3.
Points resample_pole_grid(const PoleGrid& pg, const Grid& grid);

/// Read either kind of grid-surface file: an even second header number is our layout
/// (read_grid_surface), an odd one the pole-including layout (resampled onto `target`).
GridSurface read_any_grid_surface(const std::string& path, const Grid& target);

}  // namespace atlas::sphere

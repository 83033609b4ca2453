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

}  // namespace atlas::sphere

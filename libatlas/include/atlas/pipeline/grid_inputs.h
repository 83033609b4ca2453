#pragma once
/// Grid-surface files as inputs (the `atlas register A B` / `atlas geodesic A B` file mode):
/// either layout (ours, or the pole-including elasticMetrics layout, resampled), on one grid,
/// normalised, and with landmark files brought to one standard layout by the landmark warp.
#include <optional>
#include <string>
#include <vector>

#include "atlas/landmarks/landmark_set.h"
#include "atlas/shape_space/pre_shape.h"
#include "atlas/sphere/grid.h"
#include "atlas/sphere/landmark_warp.h"

namespace atlas::pipeline {

/// A grid-surface file: the surface on `grid`, and the file's own samples and their directions
/// on S^2 (landmark files index those samples).
struct GridInput {
  std::string path;
  sphere::Grid grid;
  Points f;            ///< on `grid`, in the file's units
  Points sample_dirs;  ///< direction of every sample of the file (its own layout)
  Points samples;      ///< the file's samples
};

/// @param target  the grid to resample onto: a pole-layout file always is; a file in our layout
///                only with `force` (else it keeps its own grid). @throws IoError naming the file.
GridInput read_grid_input(const std::string& path, const std::optional<sphere::Grid>& target, bool force);

/// Two grid-surface files as pre-shapes on one grid, with their landmarks (when files are given)
/// on one standard layout.
struct SurfacePair {
  std::shared_ptr<const sphere::Grid> grid;
  shape_space::PreShape a, b;
  int landmarks = 0;
  Points standard;                      ///< n x 3 standard positions (grid nodes); empty without landmarks
  sphere::WarpResult warp_a, warp_b;    ///< the warps that brought each file's landmarks there
};

/// @param grid_size       {} (A's grid; B must be on it) or {n_theta, n_phi} (both resampled)
/// @param landmark_files  {} or two files, one per surface: sample indices of each file's own
///                        layout or points (snapped to the nearest sample); same count and names.
///                        The standard layout is A's landmark directions snapped to coarse-grid
///                        nodes; each surface is resampled through the warp that takes its own
///                        landmarks there (warp_to_layout) and normalised.
/// @throws IoError (files), InvalidArgument (grid mismatch, not two landmark files, count or names
///         differ), NumericalError (a warp folds: the two configurations are not compatible).
SurfacePair read_surface_pair(const std::string& a, const std::string& b, const std::vector<int>& grid_size,
                              const std::vector<std::string>& landmark_files);

}  // namespace atlas::pipeline

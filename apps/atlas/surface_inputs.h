#pragma once
// Shared by `atlas register` and `atlas geodesic`: reading grid-surface inputs (either layout),
// their landmark directions, and exporting grid meshes with correspondence colours.
#include <optional>
#include <string>

#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/tri_mesh.h"
#include "atlas/sphere/landmark_warp.h"
#include "atlas/sphere/grid.h"

namespace atlas::app {

struct Input {
  std::string path;
  sphere::Grid grid;
  Points f;            // on `grid`
  Points sample_dirs;  // direction of every sample of the file (its own layout)
  Points samples;      // the file's samples (for snapping landmark points)
};

Input load(const std::string& path, const std::optional<sphere::Grid>& target, bool force);
Points landmark_dirs(const Input& in, const landmarks::LandmarkSet& set);
mesh::VertexColors node_colors(const sphere::Grid& g);
void export_pair(const std::string& dir, const sphere::Grid& g, const Points& f1, const Points& reg);

/// Both inputs on one grid (`grid_arg`: optional N_THETA N_PHI), normalised. @throws on mismatch.
void load_pair(const std::string& a, const std::string& b, const std::vector<int>& grid_arg, Input& A, Input& B);

/// Landmarks for a pair of inputs: the two files (same count and names), the standard layout
/// (A's landmark directions snapped to coarse-grid nodes) and the warps of both onto it.
/// @throws IoError (files), InvalidArgument (not two files, mismatch), NumericalError (a warp folds).
struct LandmarkSetup {
  int count = 0;
  Points standard;
  sphere::WarpResult warp_a, warp_b;
};
LandmarkSetup prepare_landmarks(const std::vector<std::string>& files, const Input& A, const Input& B,
                                const sphere::Grid& g);

}  // namespace atlas::app

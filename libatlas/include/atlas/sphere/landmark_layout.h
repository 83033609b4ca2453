#pragma once
/// Standard landmark positions on S^2 for a collection (the points every shape's landmarks are
/// moved to before registration), and the icosahedral rotations for landmark-free initialisation.
#include <utility>
#include <vector>

#include "atlas/sphere/grid.h"

namespace atlas::sphere {

/// The mirror of S^2 used for left/right symmetry: (x, y, z) -> (x, -y, z). It maps grid node
/// (i, j) to (i, (n_phi - j) mod n_phi), so a mirror-symmetric layout stays on grid nodes.
Vec3 mirror(const Vec3& s);

/// pi for n landmarks: pi[a] = b and pi[b] = a for every left/right pair (a, b), pi[k] = k
/// otherwise. @throws InvalidArgument when a pair names an index out of range, a landmark twice,
/// or one landmark in two pairs.
std::vector<int> mirror_permutation(int n, const std::vector<std::pair<int, int>>& pairs);

/// Whether a layout (n x 3 unit vectors) is mirror-symmetric: mirror(s_pi(j)) = s_j for every j
/// (to 1e-9, the node tolerance of node_indices). @throws as mirror_permutation.
bool is_mirror_symmetric(const Points& standard, const std::vector<std::pair<int, int>>& pairs);

struct LayoutOptions {
  /// Landmarks keep at least this colatitude from either pole, degrees [30].
  double min_pole_distance_deg = 30.0;
  /// Snap to nodes of the grid coarsened by this factor in both directions [3], so the landmarks
  /// stay nodes on the coarse levels of registration; 1 snaps to the grid itself. Used only when
  /// the grid is divisible by it (coarse_grid nests); on other grids the landmarks snap to the
  /// grid's own nodes and registration's coarse levels (sphere::level_grid) hold them through the
  /// constrained fields.
  int coarse_factor = 3;
};

/// n well-spread positions (greedy farthest-point choice among eligible grid nodes), on grid
/// nodes, away from the poles. When mirror_pairs are given the layout is mirror-symmetric:
/// mirror(s_a) = s_b for every pair (a, b), and every unpaired landmark lies on the mirror plane.
/// @return n x 3 unit vectors. @throws InvalidArgument for bad pairs or too many landmarks.
Points standard_layout(const sphere::Grid& grid, int n, const std::vector<std::pair<int, int>>& mirror_pairs = {},
                       const LayoutOptions& opts = {});

/// A layout from example positions (for instance one shape's landmark positions on S^2), kept
/// away from the poles and snapped to (coarse) grid nodes. With mirror_pairs it is also
/// symmetrised (pairs averaged through the mirror, unpaired ones put on the mirror plane); without
/// pairs the positions are only snapped. @throws InvalidArgument if two landmarks snap to one node.
Points layout_from_positions(const sphere::Grid& grid, const Points& positions,
                             const std::vector<std::pair<int, int>>& mirror_pairs = {},
                             const LayoutOptions& opts = {});

/// Index of the grid node at each position (must be a node to 1e-9). @throws InvalidArgument.
std::vector<int> node_indices(const sphere::Grid& grid, const Points& positions);

/// The 60 rotations of the icosahedral group (identity first).
std::vector<Rotation> icosahedral_rotations();

}  // namespace atlas::sphere

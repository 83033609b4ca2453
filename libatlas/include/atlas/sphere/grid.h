#pragma once
/// The sampling grid on S^2 on which every surface f: S^2 -> R^3 is stored.
///
/// Colatitude theta_i = (i + 1/2) * pi / n_theta, i = 0..n_theta-1 (cell centres, half a cell
/// off the poles; no node at a pole). Azimuth phi_j = j * 2 pi / n_phi, j = 0..n_phi-1, periodic,
/// n_phi even so that the point across a pole is again a grid column. Node k = i * n_phi + j
/// (theta outer, phi inner); unit vector (sin t cos p, sin t sin p, cos t).
/// Quadrature: w_i = dphi * (cos(theta_i - dtheta/2) - cos(theta_i + dtheta/2)), the exact area of
/// the node's cell; the weights sum to 4 pi. Integral of u over S^2 ~ sum_k w_k u_k (2nd order).
#include "atlas/core/types.h"

namespace atlas::sphere {

class Grid {
 public:
  static constexpr int kDefaultNTheta = 72;   ///< default: 72 x 144 = 10368 nodes
  static constexpr int kDefaultNPhi = 144;
  /// The largest grid (33.5 M nodes, about 0.8 GB per surface): the limits of `atlas init`.
  static constexpr int kMaxNTheta = 4096, kMaxNPhi = 8192;

  /// @throws InvalidArgument unless 2 <= n_theta <= kMaxNTheta and n_phi is even, 4 to kMaxNPhi.
  explicit Grid(int n_theta = kDefaultNTheta, int n_phi = kDefaultNPhi);

  int n_theta() const { return n_theta_; }
  int n_phi() const { return n_phi_; }
  int size() const { return n_theta_ * n_phi_; }
  double dtheta() const { return dtheta_; }
  double dphi() const { return dphi_; }
  double theta(int i) const { return (i + 0.5) * dtheta_; }
  double phi(int j) const { return j * dphi_; }
  int index(int i, int j) const { return i * n_phi_ + j; }
  /// Column neighbours along a ring (periodic) and the column across a pole, j + n_phi / 2 mod
  /// n_phi; without an integer division, for the loops that visit every node.
  int next_column(int j) const { return j + 1 == n_phi_ ? 0 : j + 1; }
  int prev_column(int j) const { return j == 0 ? n_phi_ - 1 : j - 1; }
  int across_pole(int j) const { return j < n_phi_ / 2 ? j + n_phi_ / 2 : j - n_phi_ / 2; }

  /// Quadrature weight of every node (#N); equal along a ring.
  const Eigen::VectorXd& weights() const { return weights_; }
  /// Weight of one node of ring i.
  double ring_weight(int i) const { return ring_weights_[i]; }
  /// sin(theta_i) per ring (#n_theta).
  const Eigen::VectorXd& sin_theta() const { return sin_theta_; }
  /// Unit vectors of the nodes (#N x 3).
  const Points& points() const { return points_; }
  /// Orthonormal frame at each node (#N x 3): e_theta (southward) and e_phi (eastward).
  const Points& e_theta() const { return e_theta_; }
  const Points& e_phi() const { return e_phi_; }

  /// Signed volumes a . (b x c) of the unit-sphere triangles (a, b, c) of grid_triangulation,
  /// the reference areas of min_jacobian (sphere_map.h): for rings i < n_theta - 1 the two
  /// triangles of node (i, j) at 2 index(i, j) and 2 index(i, j) + 1, then the north fan's
  /// n_phi triangles (pole, (0, j), (0, j + 1)), then the south fan's ((n_theta - 1, j + 1),
  /// (n_theta - 1, j)). #(2 n_phi n_theta), computed once with the grid.
  const Eigen::VectorXd& triangle_volumes() const { return triangle_volumes_; }

  bool operator==(const Grid& o) const { return n_theta_ == o.n_theta_ && n_phi_ == o.n_phi_; }
  bool operator!=(const Grid& o) const { return !(*this == o); }

 private:
  int n_theta_, n_phi_;
  double dtheta_, dphi_;
  Eigen::VectorXd ring_weights_, weights_, sin_theta_, triangle_volumes_;
  Points points_, e_theta_, e_phi_;
};

}  // namespace atlas::sphere

namespace atlas::sphere {

/// A closed triangle mesh over the grid, for export and display: the #N nodes followed by two
/// pole vertices (index N = north, N+1 = south); quads between neighbouring rings split in two,
/// fans around the poles, periodic in azimuth. #F = 2 n_phi (n_theta - 1) + 2 n_phi. Outward
/// oriented for the unit sphere.
Faces grid_triangulation(const Grid& g);

/// The grid coarsened by `factor` in both directions when its nodes are nodes of `g` (factor odd,
/// n_theta and n_phi divisible by it, n_phi / factor even, at least 4 rings left); else `g` itself.
Grid coarse_grid(const Grid& g, int factor);

/// The grid of a coarse level (registration, path straightening) for any grid: coarse_grid(g,
/// factor) when that nests (its nodes are nodes of g); otherwise, for factor > 1, a grid of
/// round(n_theta / factor) rings and the even n_phi nearest n_phi / factor (50 x 100 -> 17 x 34,
/// 100 x 200 -> 33 x 66), whose nodes are not nodes of g: fields move onto it by interpolation
/// (transfer() in grid_ops.h). g itself for factor <= 1, or when fewer than 4 rings or 4 columns
/// would be left, or the result would not be coarser.
Grid level_grid(const Grid& g, int factor);

/// true when every node of `coarse` is a node of `fine`: the same grid, or `coarse` is `fine`
/// coarsened by an odd factor that divides both sizes (coarse_grid).
bool nests(const Grid& fine, const Grid& coarse);

/// Vertex positions for grid_triangulation(): the surface values at the nodes, and at each pole
/// the mean of the nearest ring. #(N+2) x 3.
Points grid_mesh_vertices(const Grid& g, const Points& f);

}  // namespace atlas::sphere

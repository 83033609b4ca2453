#pragma once
/// Registration of two surfaces over SO(3) x Gamma_0 (Kurtek et al. 2013, sec. 3.1-3.2):
/// minimise E(O, gamma) = || q1 - O (q2, gamma) ||^2 where (q2, gamma) is the q-map of f2 o gamma,
/// alternating Procrustes rotations and gradient steps on gamma in a basis of tangent fields
/// that vanish at the landmarks, coarse to fine in harmonic degree and grid.
///
/// gamma is kept as a grid -> S^2 map G (G(s_ij) = gamma(s_ij)); every evaluation resamples the
/// original source f2 at G. A step is G <- G o exp(eps v): exponential map of the descent field v
/// (the L2 gradient of E, projected on the constrained basis; see GradientForm),
/// composition by interpolation of G, Armijo backtracking, a displacement cap
/// eps max|v| <= kappa pi / (2 L), and rejection of maps whose cell area ratio falls below
/// min_jacobian. Landmark nodes are held exactly: v = 0 there, and G keeps at each landmark node
/// the value it had initially (the source's own landmark position; the standard position itself
/// when there is no initial map).
/// Deterministic: the same inputs give bitwise the same result whatever the thread count.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "atlas/sphere/grid.h"
#include "atlas/sphere/surface_source.h"

namespace atlas::registration {

/// How the descent direction is computed (see src/registration/register_surfaces.cpp): the exact discrete
/// derivative of E (default), or the continuum formula g - grad h (docs/registration.md).
enum class GradientForm { Discrete, Continuum };

/// What the optional per-step callback sees (after every accepted gamma step).
struct RegistrationStep {
  int level = 0, iteration = 0, degree = 0;
  double energy = 0, min_jacobian = 0;
  const sphere::Grid* grid = nullptr;  ///< the level's grid
  const Points* gamma = nullptr;       ///< the map on that grid
};

/// An optional intrinsic feature term added to the registration energy:
///   E_h(G) = weight x sum_c || h1_c - h2_c o G ||^2   (grid L2 on S^2, no Jacobian factor),
/// where h1 (#N x C on f1's grid) and h2 (C fields on S^2 in f2's parameterisation) are C scalar
/// features per point, e.g. the geodesic distances to the landmarks (pipeline/feature_maps.h).
/// Features that do not change with pose (intrinsic ones) pull gamma towards the isometric
/// correspondence, which the extrinsic q-map energy alone does not see (docs/evaluation.md).
/// weight 0 (or no source) = the plain q-map energy. A term belongs to one ordered pair (h1 is the
/// fixed shape's): distances and log maps refuse an active one.
struct FeatureTerm {
  double weight = 0;
  Eigen::MatrixXd target;                              ///< h1, #N x C
  std::shared_ptr<const sphere::FieldSource> source;   ///< h2, C channels
  bool active() const { return weight > 0 && source != nullptr; }
};

struct RegistrationOptions {
  std::vector<int> degrees = {3, 6, 10};         ///< harmonic degree per level (coarse to fine)
  std::vector<int> max_iterations = {60, 60, 80};  ///< gamma steps per level
  /// Levels before the last run on the grid coarsened by this factor [3] (sphere::level_grid: the
  /// nested grid when the sizes divide by it, else a grid of about size / factor reached by
  /// interpolation); 1 = every level on the full grid. With landmarks and a nested grid the
  /// landmarks must be its nodes too, else every level runs on the full grid.
  int coarse_factor = 3;
  double rel_tol = 1e-5;      ///< a level stops when 3 steps in a row decrease E by less than this, relatively
  double kappa = 0.5;         ///< displacement cap factor
  double armijo = 1e-4;       ///< sufficient-decrease constant
  /// Smallest accepted cell area ratio of the map: a step is taken only if it keeps the map above
  /// this (or, from an initial gamma already below it, no lower than it was); the coarse levels'
  /// increment is carried to the full grid only as far as it keeps it so.
  double min_jacobian = 0.05;
  /// A level whose steepest descent is blocked by the floor (every step it tries shrinks a cell
  /// below it) goes on along the floor instead of stopping: from then on each direction is
  /// replaced by the nearest one that does not shrink the cells within 1.5 times the floor, to
  /// first order (at most 16 of them, the smallest), and the level stops when none of those is a
  /// descent direction (docs/registration.md, "Sliding along the floor"). Off here, so a registration stops
  /// at the first block (the floor then also acts as a stop, which the correspondence presets of
  /// docs/evaluation.md were tuned with); on in the shape-space quantities (shape_distance,
  /// log_map and what builds on them: minimising_options()), whose values are minima over gamma.
  bool slide_on_floor = false;
  int rotation_every = 5;     ///< Procrustes update every this many gamma steps
  bool optimise_rotation = true;
  bool rotation_search = true;  ///< without landmarks: start from the best of the 60 icosahedral rotations
  GradientForm gradient = GradientForm::Discrete;
  /// Optional feature term (E = q-map energy + feature energy; the rotation sees only the first).
  FeatureTerm features;
  /// Called after every accepted step from serial code; returning false stops the registration
  /// (status Cancelled). Empty = no callback.
  std::function<bool(const RegistrationStep&)> on_step;
};

/// The registration options of a shape-space quantity (a distance, a log map, a mean): the
/// defaults with slide_on_floor on. A distance is a minimum over gamma, so a descent that can still
/// lower E without breaking the floor should (measured on issue 20's pairs, docs/geodesics.md).
RegistrationOptions minimising_options();

enum class RegistrationStatus { Converged, MaxIterations, Cancelled };
const char* to_string(RegistrationStatus s);

struct LevelReport {
  int degree = 0, n_theta = 0, n_phi = 0, iterations = 0, fields = 0;
  int slid = 0;  ///< accepted steps along a direction turned off the floor's cells (slide_on_floor)
  double energy_start = 0, energy_end = 0, seconds = 0;
};

struct RegistrationResult {
  Points gamma;                 ///< #N x 3: gamma(grid node), unit vectors
  Rotation rotation = Rotation::Identity();  ///< O
  Points registered;            ///< #N x 3: O (f2 o gamma), the registered f2
  Eigen::VectorXd energy;       ///< E after every accepted step or rotation update, on each level's grid
                                ///< (non-increasing within a level)
  /// The energies below are the whole objective (q-map energy plus the feature term, if any).
  double initial_energy = 0;    ///< E on the full grid at the start (initial gamma, rotation search, Procrustes)
  double final_energy = 0;      ///< E at the end, on the full grid; never above initial_energy (the start is returned if the levels end worse)
  double final_feature_energy = 0;  ///< the feature term's part of final_energy (0 without one)
  int iterations = 0;           ///< accepted gamma steps, all levels
  int rotation_search_index = -1;  ///< icosahedral rotation chosen (-1: no search)
  double min_jacobian = 1;      ///< smallest cell area ratio of the final gamma
  /// The coarse levels' increment is carried to the full grid only as far as it keeps the floor:
  /// the smallest fraction of it kept (1: all of it, or no coarse level; 0: none, the coarse
  /// levels' steps were lost)
  double coarse_fraction = 1;
  bool start_restored = false;  ///< the levels ended above the start's E on the full grid, so the start was returned
  RegistrationStatus status = RegistrationStatus::MaxIterations;
  std::vector<LevelReport> levels;
  double seconds = 0;
};

/// Register f2 onto f1.
/// @param grid       the grid of f1 and of the result
/// @param f1         #N x 3 target surface (normalised: centroid 0, unit area)
/// @param f2         source of the surface to re-parameterise (normalised)
/// @param landmarks  n x 3 standard landmark positions, each a grid node (on a nested coarse grid
///                   also a coarse node, or the coarse levels are skipped; a coarse grid that does
///                   not nest holds them through the constrained fields only, and the last level
///                   pins them); f1 and f2 o initial_gamma must carry their landmarks there.
///                   Empty: the unconstrained group.
/// @param initial_gamma  #N x 3 initial map (e.g. warp_grid_map), empty = identity
/// @throws InvalidArgument on size mismatch, non-unit or off-node landmarks, bad options;
///         NumericalError on non-finite input or degenerate landmark constraints.
/// Cost: O(iterations x N L) with the separable transform.
RegistrationResult register_surfaces(const sphere::Grid& grid, const Points& f1, const sphere::SurfaceSource& f2,
                                     const Points& landmarks = Points(), const Points& initial_gamma = Points(),
                                     const RegistrationOptions& opts = {});

/// The registration energy on one grid, exposed for tests and diagnostics.
class RegistrationEnergy {
 public:
  RegistrationEnergy(const sphere::Grid& grid, const Points& f1, const sphere::SurfaceSource& f2, int max_degree,
                     FeatureTerm features = {});
  /// E(O, G) = || q1 - O q(f2 o G) ||^2 (+ the feature term).
  double energy(const Points& G, const Rotation& O) const;
  /// c_i = <r, phi_*(b_i)>, r = q1 - O q(f2 o G), for the fields of degree <= L: the derivative of
  /// E along G o exp(eps b_i) at eps = 0 is -2 c_i (up to discretisation).
  Eigen::VectorXd gradient(const Points& G, const Rotation& O, int L,
                           GradientForm form = GradientForm::Discrete) const;

  struct Impl;
  ~RegistrationEnergy();

 private:
  std::unique_ptr<Impl> impl_;
};

/// E at the identity re-parameterisation with the optimal rotation: min_O || q1 - O q2 ||^2,
/// the "before registration" energy of two grid surfaces (#N x 3 each, normalised).
double rigid_energy(const sphere::Grid& grid, const Points& f1, const Points& f2);

}  // namespace atlas::registration

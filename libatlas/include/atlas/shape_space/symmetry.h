#pragma once
/// Left/right symmetry of a shape (Kurtek et al. 2013, sec. 4.3; derivation in
/// docs/statistics.md, "Symmetry"): the asymmetry of f is its elastic distance to its own mirror
/// image with the paired landmarks swapped, and the midpoint of that geodesic is its symmetrised
/// shape.
///
/// With the mirror sigma(x, y, z) = (x, -y, z) of S^2 (sphere::mirror) and the reflection
/// R = diag(1, -1, 1) of R^3 (any other reflection differs by a rotation, which registration
/// removes), the mirror image is g(s) = R f(sigma(s)). Landmark j of g is the reflection of
/// landmark pi(j) of f (pi swaps the indices of each pair, fixes the unpaired ones), and it sits
/// at sigma(s_pi(j)). When the standard layout is mirror-symmetric (sigma(s_pi(j)) = s_j, as
/// param::parameterise_shape makes it for landmarks with pairs) that is s_j already, and since
/// sigma maps grid node (i, j) to node (i, (n_phi - j) mod n_phi) with the same weight, g is
/// exact on the grid (no resampling). Otherwise g is resampled through the landmark warp onto the
/// standard layout (shape_space::warp_to_layout). sigma and R both reverse orientation, so g keeps
/// outward normals; centroid and area are kept, so g is again a pre-shape.
///
/// asymmetry(f) = d(f, g) (shape_space::shape_distance, g registered onto f over rotations and
/// landmark-fixing re-parameterisations); 0 exactly for a symmetric shape, and invariant under
/// rotation and re-parameterisation of f. The symmetrised shape is the normalised midpoint of the
/// geodesic from f to the registered g, which is (to the accuracy of the path) mirror-symmetric.
///
/// Before the score, f's parameterisation is made mirror-symmetric in a few rounds
/// (SymmetryOptions::symmetrise_rounds; docs/statistics.md, "Symmetric parameterisation"): if
/// O g o gamma ~ f, then sigma gamma sigma ~ gamma^-1, and f o psi with psi(s) the midpoint on S^2 of
/// s and sigma(gamma(sigma(s))) (a first-order gamma^-1/2) is a copy of f whose mirror image needs
/// little re-parameterisation. Every round registers the mirror image of the current copy f o Psi
/// again; the score is the geodesic of the round whose registration energy is lowest (a round that
/// fails numerically ends the rounds). This lets registration, a local descent, reach further into
/// the re-parameterisation between f and its mirror image, and it makes the symmetrised midpoint's
/// own parameterisation nearly symmetric on the grid. f o Psi is evaluated from f's source (give
/// f its mesh, e.g. pipeline::normalised_mesh_source, for exact resampling).
/// Pure functions; deterministic like shape_distance.
#include <utility>
#include <vector>

#include "atlas/shape_space/pre_shape.h"
#include "atlas/shape_space/shape_distance.h"
#include "atlas/sphere/landmark_layout.h"

namespace atlas::shape_space {

using MirrorPairs = std::vector<std::pair<int, int>>;

/// The reflection R = diag(1, -1, 1) of R^3 paired with sphere::mirror.
Eigen::Matrix3d reflection();

/// pi (the landmarks' left/right permutation) and the mirror-symmetry test of a layout live with
/// the layouts (sphere/landmark_layout.h); named here too, where symmetry analysis uses them.
using sphere::is_mirror_symmetric;
using sphere::mirror_permutation;

/// The mirror image g = R f o sigma with its landmarks relabelled (see the file comment), a
/// pre-shape with f's standard landmarks. An involution (to round-off) on a mirror-symmetric
/// layout; otherwise one up to the landmark warp. @param resampled  if non-null, set to whether
/// the landmark warp was needed (the layout is not mirror-symmetric).
/// @throws InvalidArgument (bad pairs), NumericalError (the warp folds).
PreShape mirror_image(const PreShape& f, const MirrorPairs& pairs, bool* resampled = nullptr);

struct SymmetryOptions {
  /// The distance options; landmarks are set from the shape. One-way by default: registering f
  /// onto g is the mirror image of registering g onto f (sigma maps the grid and its weights onto
  /// themselves), so the symmetric distance would only repeat the work.
  DistanceOptions distance = [] {
    DistanceOptions o;
    o.symmetric = false;
    return o;
  }();
  /// Rounds that make the parameterisation mirror-symmetric first (see the file comment) [2];
  /// each costs one more registration. 0 = score f as it is parameterised (one registration).
  /// Only on a mirror-symmetric layout (without one, the mirror image is resampled through the
  /// landmark warp and the rounds are skipped).
  int symmetrise_rounds = 2;
  static constexpr int kMaxRounds = 20;  ///< the most rounds accepted (InvalidArgument beyond)
};

struct SymmetryResult {
  double asymmetry = 0;   ///< d(f, mirror image): the geodesic length
  double chord = 0;       ///< || Q(f) - Q(registered g) ||, a lower bound of the asymmetry
  Points mirror;          ///< #N x 3 the mirror image g (before registration)
  Points symmetrised;     ///< #N x 3 the normalised midpoint of the geodesic (path_midpoint; landmarks at the standard positions)
  bool resampled = false; ///< the layout was not mirror-symmetric (g went through the landmark warp)
  /// The copy f o Psi that was scored: Psi (#N x 3 unit vectors, Psi(s_k); the identity when no
  /// round was kept). mirror, symmetrised and distance belong to that copy; landmarks are fixed.
  Points parameterisation;
  int rounds = 0;            ///< re-parameterisation rounds taken (<= symmetrise_rounds; fewer when one would fold Psi)
  int scored_round = 0;      ///< the round whose registration was scored (0: f itself)
  std::vector<double> round_energies;  ///< the registration energy of every round, 0 first
  /// registration of g onto f o Psi and the geodesic path (its times are the scored round's
  /// registration and the path only)
  DistanceResult distance;
  double seconds = 0;       ///< the whole score, every round included
};

/// The normalised arc-length midpoint of a path (where half its length is run, linearly
/// interpolated within that segment; F_{T/2} for a constant-speed path) as a pre-shape with
/// `landmarks`.
/// @throws InvalidArgument for an empty path.
PreShape path_midpoint(std::shared_ptr<const sphere::Grid> grid, const geodesic::PathResult& path,
                       const Points& landmarks);

/// Asymmetry and symmetrised shape of f. Cost: 1 + symmetrise_rounds registrations and one path
/// straightening. @throws InvalidArgument (negative rounds), as mirror_image and shape_distance.
SymmetryResult symmetry_score(const PreShape& f, const MirrorPairs& pairs, const SymmetryOptions& opts = {});

}  // namespace atlas::shape_space

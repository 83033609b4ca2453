#pragma once
/// Intrinsic feature maps for the registration's feature term (registration/register_surfaces.h,
/// FeatureTerm): the geodesic distances from a shape's landmarks to every point, divided by
/// sqrt(area), read through the shape's spherical embedding as fields on S^2 (one channel per
/// landmark, one point location per query for all of them).
///
/// Why these: between two poses of a nearly isometric class the distance from a point to a given
/// landmark is nearly the same in every pose, so the true correspondence makes the two shapes'
/// feature maps agree, while the q-map energy, which compares positions in space, prefers maps
/// that slide points along bent limbs (docs/evaluation.md, "Where the error comes from").
/// Distances are scale-normalised (unit-area units), so shapes of any size are comparable.
/// Cost: one heat-method factorisation (mesh/heat_geodesic.h) and one solve per landmark, about
/// 0.1-0.3 s for a 20-50k vertex mesh with 8 landmarks.
#include <memory>
#include <vector>

#include "atlas/mesh/tri_mesh.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid.h"
#include "atlas/sphere/surface_source.h"

namespace atlas::pipeline {

struct LandmarkFeatureOptions {
  /// heat-method time t / area [1/500]: large enough that the heat stays above round-off across
  /// the whole shape (with the default t = h^2 it falls below 1e-16 of its peak a few dozen edges
  /// from the source, and the far distances are noise), small enough to smooth over only
  /// ~0.045 sqrt(area)
  double heat_time = 1.0 / 500;
  /// s of the saturation d -> s (1 - exp(-d / s)) in unit-area units [0.5]; 0 = raw distances.
  /// Chosen on the first four poses of the TOSCA cats, dogs and horses (docs/evaluation.md):
  /// s = 0.3 / 0.5 / 0.8 / raw gave class means 0.031 / 0.030 / 0.031 / 0.035 on cats.
  double saturation = 0.5;
};

/// #V x n: the heat-method geodesic distance d from landmark vertex j (column j) to every vertex,
/// divided by sqrt(area of the mesh), saturated as s (1 - exp(-d / s)). @throws InvalidArgument (a
/// landmark out of range, none, bad options), NumericalError (the heat method's factorisation
/// fails on a degenerate mesh, or non-finite distances).
Eigen::MatrixXd landmark_distance_features(const mesh::TriMesh& mesh, const std::vector<int>& landmark_vertices,
                                           const LandmarkFeatureOptions& opts = {});

struct HksFeatureOptions {
  /// heat kernel signature times (unit-area units, landmarks/hks.h) [0.005, 0.02, 0.1]: from the
  /// scale of a foot or an ear to that of a limb
  std::vector<double> times = {0.005, 0.02, 0.1};
  /// each channel's rms after centring [0.1], against landmark-distance channels of 0.2-0.4.
  /// Chosen on the TOSCA quadrupeds' first four poses (docs/evaluation.md): 0.1 and 0.3 gave the
  /// held-out cats 0.037 and 0.037, against 0.040 without the channels
  double scale = 0.1;
  int eigenpairs = 50;  ///< K of the Laplace spectrum (truncation exp(-lambda_49 t) ~ 1e-3 at t = 0.005)
};

/// #V x times.size(): log HKS(x, t) at each time, centred and scaled to rms `scale` with vertex
/// areas as weights (so the mesh's sampling density does not matter). Intrinsic and local: it
/// changes little between poses and, unlike the distances, does not add up stretch along a path.
/// Cost: one Laplace spectrum (0.4-1 s for 20-50k vertices). @throws InvalidArgument (no or
/// non-positive times, scale < 0), NumericalError (the eigen-solver does not converge).
Eigen::MatrixXd hks_features(const mesh::TriMesh& mesh, const HksFeatureOptions& opts = {});

/// The features of the dense-correspondence preset: the landmark distances, then (scale > 0) the
/// HKS channels. #V x (n + times.size()).
Eigen::MatrixXd correspondence_features(const mesh::TriMesh& mesh, const std::vector<int>& landmark_vertices,
                                        const LandmarkFeatureOptions& distances = {}, const HksFeatureOptions& hks = {});

/// Per-vertex features (#V x n) through a spherical embedding (#V x 3 unit vectors, no flipped
/// triangles): n fields on S^2, barycentric in the embedding's triangles
/// (param::SphericalMesh::interpolate). @throws InvalidArgument on mismatched sizes.
std::shared_ptr<const sphere::FieldSource> feature_source(const mesh::TriMesh& mesh, const Points& embedding,
                                                          const Eigen::MatrixXd& features);

/// The feature term for registering B onto A: A's features resampled on `grid` (the targets) and
/// B's as sources, with the given weight. Both must have the same number of columns (the same
/// landmarks in the same order). @throws InvalidArgument on mismatched features.
registration::FeatureTerm feature_term(const sphere::Grid& grid, const mesh::TriMesh& mesh_a, const Points& embedding_a,
                                       const Eigen::MatrixXd& features_a, const mesh::TriMesh& mesh_b,
                                       const Points& embedding_b, const Eigen::MatrixXd& features_b, double weight);

}  // namespace atlas::pipeline

#pragma once
/// From a closed genus-0 mesh with landmarks to a grid surface: spherical embedding
/// (param::embed_on_sphere), landmarks moved exactly onto their standard positions when the
/// refinement reaches EmbedOptions::landmark_level vertices (a rotation, then the kernel warp of
/// sphere/landmark_warp.h; the landmarks are then held while the rest is inserted),
/// resampling onto the grid, and the quality report (flips, area distortion, two-sided fidelity).
/// This is the step `atlas param` and `atlas add` run for every shape.
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "atlas/mesh/tri_mesh.h"
#include "atlas/param/param_quality.h"
#include "atlas/param/spherical_embedding.h"
#include "atlas/sphere/grid.h"

namespace atlas::param {

struct ParamOptions {
  EmbedOptions embed;  ///< including the landmark level and stages
  bool fidelity = true;       ///< compute the (two-sided) resampling fidelity
  /// When the staged landmark warp fails (even at full resolution), carry the landmarks onto their
  /// targets by the landmark flow instead (a diffeomorphism of S^2 for any distinct landmarks;
  /// EmbedOptions::on_landmark_flow: the untangling path and the checked flow).
  /// false: that failure is an error (the behaviour before the flow).
  bool landmark_flow = true;
  /// Starts of the embedding (EmbedOptions::start 0 .. n-1), each a whole parameterisation;
  /// the one with the lowest final embedding energy is kept (ties: the lower start); a start that
  /// fails is left out (an error only when all fail). 1..8; cost n times one (the first shape of a
  /// collection, without targets, 2n - 1: its starts run again onto the layout chosen), the starts
  /// side by side on the threads there are (the result does not depend on their number; memory
  /// up to one embedding's per thread). Default 3: measured on TOSCA, leave-one-out accuracy
  /// 79.2% / 75.0% against 70.8% / 66.7% with 1, mean correspondence error 0.0206 against 0.0245
  /// (docs/parameterisation.md, "Embedding starts"). 1 is the behaviour before the option, and
  /// the only value with which embed.start is used (with more, the starts are 0 .. n-1).
  /// ParamResult::seconds_embed is the starts' wall time.
  int embedding_starts = 3;
  /// Left/right landmark pairs (indices into the landmarks; landmarks/landmark_set.h), used only
  /// when no targets are given: the layout chosen is then mirror-symmetric (sphere::mirror maps
  /// each landmark's position onto its partner's, unpaired ones lie on the mirror plane y = 0),
  /// which symmetry analysis needs (shape_space/symmetry.h). Landmark data rather than an
  /// option: not part of the options JSON.
  std::vector<std::pair<int, int>> mirror_pairs;
};

struct ParamResult {
  Points embedding;          ///< #V x 3 unit vectors, no flipped face
  Points targets;            ///< n x 3 landmark positions on S^2 (given, or chosen here)
  Points samples;            ///< #N x 3 the mesh sampled at the grid nodes (mesh units)
  DistortionStats distortion;
  FidelityStats fidelity;
  EmbedStats embed_stats;
  int warp_steps = 0;        ///< steps of the landmark warp, all stages (0: no landmarks)
  double max_landmark_move = 0;  ///< largest chord from a rotated landmark to its target
  double landmark_error = 0; ///< largest distance between a landmark vertex and its target (chord)
  double seconds_embed = 0, seconds_landmarks = 0, seconds_resample = 0, seconds_quality = 0;
  double area_weight = 0;  ///< the theta the embedding was made with (ParamOptions::embed)
  int embedding_starts = 1;  ///< starts tried (ParamOptions::embedding_starts)
  int start = 0;             ///< the start kept (EmbedOptions::start)
};

/// @param mesh      closed, consistently oriented genus-0 mesh (repair it first)
/// @param landmarks n vertex ids (may be empty)
/// @param targets   n x 3 unit vectors where the landmarks must end; when absent they are the
///                  landmarks' own embedded positions, turned away from the poles by an
///                  icosahedral rotation and snapped to coarse-grid nodes
///                  (sphere::layout_from_positions): the first shape of a collection
///                  defines the layout. With opts.mirror_pairs the rotation first turns the
///                  landmarks' plane of symmetry (the plane that best swaps each pair and holds
///                  the unpaired landmarks) onto y = 0, then turns about the y axis to keep them
///                  away from the poles, and the layout is symmetrised. Either way the shape then
///                  takes the Procrustes rotation onto the targets so chosen, as a later shape
///                  does: an identical copy given these targets gets the same result, bit for bit.
/// Landmarks: first the staged kernel warp on the coarse mesh (the fast path); if it tips over
/// faces it cannot untangle even at full resolution, the landmark flow of sphere/landmark_flow.h
/// applied to the 1000-vertex level of an embedding made without the landmark constraint, the
/// faces it tips over untangled (param/sphere_untangle.h) and the refinement continued with the
/// landmarks held (embed_stats.untangle_path = 1); should that fail, the checked flow on a finer
/// level (embed_stats.flow_legs > 0, untangle_path = 0). On meshes of fewer than 2000 vertices the
/// checked flow goes first. Every way the landmarks end exactly on the targets with no flipped
/// face. Cost when a fallback is needed: the refinement two or three times plus the untangling
/// (CGAL cow, 2.9k vertices: 3.1 s in all; camel, 9.8k: 5.0 s; bunny00, 37.7k: 27 s, most of it
/// the staged warp's retries).
/// @throws InvalidArgument (not a sphere, bad landmark ids or targets, two landmarks on one vertex,
///         two coincident targets), NumericalError (the landmarks cannot be placed: all three
///         paths leave faces tipped over; none of the 15 CGAL meshes with 6 far-apart landmarks,
///         docs/parameterisation.md).
ParamResult parameterise_shape(const mesh::TriMesh& mesh, const std::vector<int>& landmarks,
                               const std::optional<Points>& targets, const sphere::Grid& grid,
                               const ParamOptions& opts = {});

/// The report as named figures (the keys stored in an atlas shape's `quality`, see
/// docs/atlas-format.md): param_flipped_faces, param_log_area_{mean_abs,p5,p50,p95},
/// param_fidelity_{grid_to_mesh,mesh_to_grid}_{mean,p95} (fractions of the diagonal),
/// param_landmark_error, param_warp_steps, param_seconds (wall time: with several starts, all of
/// them side by side), param_area_weight (the embedding's theta actually used), and with more than
/// one embedding start param_embedding_starts and param_embedding_start (the start kept).
std::map<std::string, double> quality_figures(const ParamResult& r);

}  // namespace atlas::param

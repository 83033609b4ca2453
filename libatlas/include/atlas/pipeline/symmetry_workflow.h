#pragma once
/// Symmetry analysis of the shapes of an atlas (the layer over shape_space/symmetry.h,
/// docs/statistics.md "Symmetry"): read a shape as a pre-shape with the atlas's standard landmarks
/// and their left/right pairs (/standard_landmarks/mirror_pairs), score it against its mirror
/// image, and optionally store the score and the symmetrised shape as /symmetry/ID
/// (docs/atlas-format.md). Results are committed after every 8 shapes, so an interrupted run
/// keeps the finished ones and never leaves a half-written entry.
#include <functional>
#include <string>
#include <vector>

#include "atlas/param/symmetric_embedding.h"
#include "atlas/shape_space/symmetry.h"

namespace atlas::pipeline {

struct StoredSymmetry {
  std::string id, name;                 ///< the shape
  shape_space::SymmetryResult result;
  double seconds = 0;                   ///< time of the analysis
  /// The score came from the shape's mesh on its symmetrised embedding (SymmetryRun), whose
  /// geodesic was shorter than the stored parameterisation's; result then belongs to that one
  bool symmetric_embedding = false;
  double embedding_asymmetry = -1;      ///< the symmetrised embedding's mean chord to its mirror (-1: none made)
  double embedding_seconds = 0;         ///< time to make it (or to find that it is skipped)
  /// The mesh's mirror gap (param::SymmetrizeResult::mirror_gap); above
  /// SymmetryRun::symmetrize.max_mirror_gap (default: none) no symmetric embedding is made. -1: not
  /// measured (no symmetric embedding asked for, no stored mesh or embedding, no pairs or landmark
  /// vertices, a layout that is not mirror-symmetric, or the embedding failed)
  double mirror_gap = -1;
};

/// How symmetry_in_atlas uses the stored meshes.
struct SymmetryRun {
  /// Also score the shape's mesh on a mirror-symmetric embedding (param/symmetric_embedding.h)
  /// where the atlas stores the mesh, its embedding and a mirror-symmetric layout with pairs, and
  /// keep whichever of the two gives the shorter geodesic: both describe the same mesh, and the
  /// distance is an infimum over parameterisations (if making or scoring it fails, the stored
  /// embedding's score stands). Cost: the embedding (0.6-34 s on TOSCA's 20-30k-vertex meshes,
  /// most of it untangling; a score takes about 0.7 s) and a second score. With
  /// `symmetrize.max_mirror_gap` set, a mesh whose mirror gap exceeds it costs only its closest
  /// points (about 0.1 s) and keeps the stored embedding's score. The meshes are read per chunk of 8 shapes
  bool symmetric_embedding = true;
  param::SymmetrizeOptions symmetrize;
};

/// What symmetry_in_atlas reports after each shape (from the calling thread), and, with `stage`
/// set, when the calling thread starts a long stage of shape `last` (so that a single shape shows
/// what it is doing): "symmetric embedding" (the mesh's, SymmetryRun) and "score on the symmetric
/// embedding"; `done` then counts the shapes finished before.
struct SymmetryProgress {
  int done = 0, total = 0;
  const StoredSymmetry* last = nullptr;
  std::string stage;  ///< "" when `last` has finished
};

/// The atlas's mirror pairs (empty when it has none: every landmark is then taken to lie on the
/// plane of symmetry). @throws IoError (not an atlas).
shape_space::MirrorPairs atlas_mirror_pairs(const std::string& atlas);

/// Asymmetry and symmetrised shape of the shapes `ids` (ids or names; empty = every parameterised
/// shape), side by side (one analysis per thread; each is deterministic, so the results do not
/// depend on the thread count). With `store`, the results go to /symmetry/ID (replacing earlier
/// ones) with the options as JSON, one commit per 8 shapes. Progress is reported from the
/// calling thread as shapes finish (`last`: one of them) and as its long stages start; it runs
/// inside the parallel loop and must not throw. @throws IoError (no such shape, not parameterised), AtlasBusy,
/// InvalidArgument (bad rounds, and bad `run.symmetrize` options when the symmetric embedding is on;
/// both checked before any work), and
/// as shape_space::symmetry_score.
std::vector<StoredSymmetry> symmetry_in_atlas(const std::string& atlas, const std::vector<std::string>& ids,
                                              const shape_space::SymmetryOptions& opts = {}, bool store = false,
                                              const std::function<void(const SymmetryProgress&)>& progress = {},
                                              const SymmetryRun& run = {});

}  // namespace atlas::pipeline

#pragma once
/// Automatic landmarks between two meshes: each mesh is embedded on S^2 without landmarks
/// (param::embed_on_sphere, the same embedding as everywhere), its Laplace spectrum gives a
/// multi-scale HKS signature (landmarks::hks_descriptor) and its HKS maxima
/// (landmarks::detect_landmarks); the candidate pool of the target is its maxima plus `pool_fps`
/// farthest-point samples; landmarks::match_landmarks then carries the source's landmarks over by
/// Mobius voting. `atlas landmarks match` and bench/landmark_detect_bench use this.
/// Cost per mesh: the embedding (1-3 s for TOSCA's 20-50k vertices) and one spectrum (1-6 s);
/// the matching itself well under a second. Errors: as the parts (InvalidArgument for a mesh
/// that is not closed genus 0, NumericalError when the eigen-solver does not converge).
#include <vector>

#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/mobius_voting.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::pipeline {

struct MatchingShape {
  landmarks::MatchShape shape;         ///< sphere and signature
  landmarks::DetectedLandmarks detected;  ///< HKS maxima (and the spectrum)
  double area = 0;
  double seconds_embed = 0, seconds_spectrum = 0;
};

MatchingShape prepare_matching_shape(const mesh::TriMesh& mesh, const landmarks::DetectOptions& detect = {});

/// The source's landmarks (vertex ids of `a`) on `b`: configurations best first.
/// B's pool is its HKS maxima plus `pool_fps` farthest-point samples; the ranking uses the
/// landmarks' geodesic distances (along the edges, in sqrt(area)); then the best configuration is
/// refined: every landmark in turn moves to the vertex within 0.2 sqrt(area) of its point whose
/// geodesic distances to the other landmarks' partners best match A's (two rounds; a landmark on
/// one of B's HKS maxima stays), so that
/// landmarks that are not HKS maxima land where they belong rather than on the coarse pool.
landmarks::MatchResult match_shapes(const mesh::TriMesh& a_mesh, const MatchingShape& a, const std::vector<int>& a_landmarks,
                                    const mesh::TriMesh& b_mesh, const MatchingShape& b, const landmarks::MatchOptions& opts = {},
                                    int pool_fps = 48);

}  // namespace atlas::pipeline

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
#include <string>
#include <vector>

#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/mobius_voting.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/tri_mesh.h"
#include "atlas/pipeline/mesh_input.h"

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
/// landmarks' geodesic distances (along the edges, in sqrt(area)) and, with
/// opts.orientation_weight > 0, the dense orientation vote of each configuration
/// (landmarks/orientation_vote.h: the landmarks' heat-method distance fields, the HKS descriptors
/// as signature, about 300 samples of A; cost = error - orientation_weight x vote), which tells a
/// symmetric shape's left-right swap apart; then the best configuration is
/// refined: every landmark in turn moves to the vertex within 0.2 sqrt(area) of its point whose
/// geodesic distances to the other landmarks' partners best match A's (two rounds; a landmark on
/// one of B's HKS maxima stays), so that
/// landmarks that are not HKS maxima land where they belong rather than on the coarse pool.
landmarks::MatchResult match_shapes(const mesh::TriMesh& a_mesh, const MatchingShape& a, const std::vector<int>& a_landmarks,
                                    const mesh::TriMesh& b_mesh, const MatchingShape& b, const landmarks::MatchOptions& opts = {},
                                    int pool_fps = 48);

/// The template of the collection mode: one mesh with its landmarks (by hand or detected, at
/// least 4: three fix a Mobius map, the others test it), read and prepared once, whose landmarks
/// are carried to every other shape by match_shapes. `atlas add --auto-landmarks` and the
/// `auto_landmarks` key of `atlas run` use it.
struct LandmarkTemplate {
  std::string mesh_path, landmark_path;
  std::string sha256;                 ///< of the mesh file (the template itself keeps its own landmarks)
  mesh::TriMesh mesh;                 ///< as read (repaired when it needed it)
  landmarks::LandmarkSet landmarks;   ///< vertex ids into `mesh`, names and mirror pairs
  MatchingShape shape;
};

/// Read and check the template (mesh, landmarks, SHA-256) without preparing it (`shape` empty).
/// @throws IoError naming the file (unreadable mesh, bad landmarks, fewer than 4 landmarks).
LandmarkTemplate read_landmark_template(const std::string& mesh_path, const std::string& landmark_path,
                                        const MeshInputOptions& opts = {});

/// read_landmark_template and then prepare_matching_shape of its mesh (1-9 s for 20-50k vertices).
/// @throws as read_landmark_template; NumericalError when the spectrum does not converge.
LandmarkTemplate load_landmark_template(const std::string& mesh_path, const std::string& landmark_path,
                                        const MeshInputOptions& opts = {});

/// The template's landmarks on `target` (vertex ids of `target`, the template's order, names and
/// pairs): the best configuration of match_shapes. `cost` is its ranking cost and `margin` the
/// runner-up's cost minus it (small: an ambiguous match, e.g. a left-right swap of a symmetric
/// shape; docs/landmarks.md). Cost: one embedding and one spectrum of the target plus the matching
/// (2-8 s for 20-50k vertices on one core).
struct CarriedLandmarks {
  landmarks::LandmarkSet set;
  landmarks::MatchResult match;
  double cost = 0, margin = 0, seconds = 0;
};

/// @param source  the target's file name, for the set and for messages
/// @throws NumericalError when no configuration is found; as prepare_matching_shape.
CarriedLandmarks carry_landmarks(const LandmarkTemplate& t, const mesh::TriMesh& target, const std::string& source,
                                 const landmarks::MatchOptions& opts = {});

}  // namespace atlas::pipeline

#pragma once
/// Spherical embedding of a closed genus-0 triangle mesh with controlled area distortion, in the
/// manner of Praun & Hoppe (2003): a progressive mesh is built by half-edge collapses down to a
/// tetrahedron, the tetrahedron is placed on S^2 as a regular one, and the vertices come back in
/// reverse order. Each returning vertex is placed inside the spherical kernel of its 1-ring (so no
/// triangle ever flips), then every level is relaxed by Gauss-Seidel moves that lower a distortion
/// energy with a barrier at degenerate triangles (a move is kept only when every triangle of the
/// star stays positively oriented).
///
/// Energy (per face, integrated over the surface, Degener et al. 2003), for the linear map J from
/// the spherical (chord) triangle to the surface triangle with singular values G >= g, after the
/// surface is scaled to the same total area as the sphere:
///     E_f = A_f * (G/g + g/G) * (G g + 1/(G g))^theta
/// The first factor measures angle distortion, the second area distortion; theta (area_weight)
/// trades them. Both factors go to infinity as a spherical triangle degenerates.
///
/// The energy uses det[u_a, u_b, u_c] / 2 as the spherical area in the area factor: it is the
/// chord area for small triangles and vanishes as a large one approaches a great circle.
/// Cost: O(#V log #V) for the simplification, and O(sweeps x #V) for the relaxation; about 1.5 s
/// for 20k vertices on one core with the defaults (see bench/param_bench).
#include <functional>
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::param {

struct EmbedOptions {
  double area_weight = 2.0;  ///< theta: weight of area against angle preservation
  /// Relaxation sweeps over all vertices each time the vertex count has grown by `level_growth`,
  /// while the mesh has at most `working_size` vertices.
  int level_sweeps = 12;
  double level_growth = 1.5;
  /// Above this size the remaining vertices are only placed and relaxed locally (with their
  /// ring), plus `final_sweeps` sweeps at full resolution.
  int working_size = 6000;
  int final_sweeps = 6;
  /// Landmark vertices: they are kept as vertices down to `landmark_level` vertices; when the
  /// refinement reaches that size, `on_landmark_level(sphere, t_from, t_to)` is called with the
  /// current embedding (rows of vertices not yet inserted are ignored) to move the landmarks
  /// from fraction t_from to t_to of their way onto the targets (t_from = 0: the call also picks
  /// the rotation). The way is covered in `landmark_stages` stages; after each the faces it
  /// tipped over are untangled and the mesh is relaxed with the landmarks held; a stage whose
  /// faces cannot be untangled is undone and retried in halves. From then on the landmarks stay
  /// where the last call put them. Moving landmarks on a coarse mesh, in stages, is far more
  /// robust than warping the final one.
  std::vector<int> landmarks;
  int landmark_level = 100;
  int landmark_stages = 4;
  std::function<void(Points& sphere, double t_from, double t_to)> on_landmark_level;
  /// The fallbacks (docs/parameterisation.md, "Landmark flow" and "Untangling"), when the staged
  /// warp fails even at full resolution; each reruns the refinement from the base and calls
  /// `on_landmark_flow(sphere)` with the current embedding, which must rotate it as the first
  /// on_landmark_level call does and return the n x 3 targets.
  /// - Untangling: the refinement without the landmark constraint up to `untangle_level`
  ///   vertices; the flow of sphere/landmark_flow.h (a diffeomorphism of S^2) applied to every
  ///   vertex of that level, the landmarks set on the targets and held, the faces whose straight
  ///   edges it tipped over untangled (param/sphere_untangle.h), the level relaxed globally
  ///   towards the surface's triangles and by `flow_sweeps` sweeps; the refinement goes on.
  /// - Checked flow: at `flow_level` vertices, on a layout relaxed towards equal equilateral
  ///   triangles, every step of the flow is halved, untangled or its faces' stars re-centred when
  ///   it would tip a face over, then `flow_sweeps` sweeps with the true energy; a checked flow
  ///   that makes no progress is retried on a level twice as fine.
  /// The untangling goes first on meshes of at least 2 x untangle_level vertices, the checked flow
  /// on smaller ones; both failing is a NumericalError naming both. Without the callback a failed
  /// staged warp is an error. Cost: the refinement two or three times, plus the untangling
  /// (seconds) or O(#V at the flow level) per checked step (hundreds of steps).
  std::function<Points(Points& sphere)> on_landmark_flow;
  int flow_sweeps = 24;
  int flow_level = 100;  ///< vertex count at which the flow runs (at least the landmark level)
  bool force_flow = false;  ///< the checked flow alone (tests, benchmarks)
  /// The untangling path alone, without the staged warp and the checked flow (tests, benchmarks).
  bool force_untangle = false;
  /// Which start the embedder takes: 0 the canonical pose rounded to multiples of 2^-24, k in
  /// 1..kMaxStart the same pose rounded to multiples of (1 + 0.37 k) 2^-24 instead
  /// (ParamOptions::embedding_starts tries several). The embedding is the same map in exact
  /// arithmetic; in floating point each start is another, equally valid embedding
  /// (docs/parameterisation.md, "The embedding's own variation"), and each is as invariant under
  /// similarity as start 0.
  int start = 0;
  static constexpr int kMaxStart = 7;
  /// The level (vertex count, at least the landmark level) at which the flow is applied and the
  /// faces untangled; the refinement then goes on to full resolution with the landmarks held,
  /// each returning vertex placed in its ring's kernel as always (so no face tips over after).
  /// Measured (CGAL meshes onto armadillo's layout; docs/parameterisation.md): at 1000 vertices
  /// bunny00 / camel / cow / triceratops end with mean |log area| 0.249 / 0.324 / 0.271 / 0.260
  /// in 1.2-3.6 s; at full resolution camel took 43 s and bunny00 failed (the tangle too large
  /// for the untangling). The untangling path goes before the checked flow on meshes of at least
  /// 2 x untangle_level vertices, after it on smaller ones (where the level is nearly the whole
  /// mesh and it distorts more).
  int untangle_level = 1000;
  /// L-BFGS iterations of param::relax_towards_surface after the untangling (0: none)
  int untangle_relax_iterations = 2000;
};

struct EmbedStats {
  int vertices = 0, base_vertices = 0, collapses = 0;
  int forced_collapses = 0;  ///< collapses accepted without the geometric check (to reach 4 vertices)
  int sweeps = 0;            ///< relaxation sweeps, counted at their mesh size
  double seconds_simplify = 0, seconds_refine = 0;
  double energy = 0;         ///< final energy / surface area (>= 2^(1+theta), equality: isometry)
  /// Landmark placement by the diffeomorphic flow (the fallback when the staged warp fails): legs
  /// flown (0: the staged warp placed the landmarks), flow steps, repairs of near-flipping faces.
  int flow_legs = 0, flow_steps = 0, flow_repairs = 0;
  double seconds_flow = 0;
  /// The untangling path: 1 when it placed the landmarks; faces the flow tipped over, L-BFGS
  /// iterations of the untangling.
  int untangle_path = 0, untangled_faces = 0, untangle_iterations = 0;
};

/// Embed a closed, consistently oriented genus-0 mesh on S^2. The embedder works on the mesh in a
/// canonical pose (centred, on its principal axes, unit area, rounded to multiples of 2^-24, or of
/// (1 + 0.37 k) 2^-24 for EmbedOptions::start k), so
/// that a scaled, turned, reflected or moved copy gets the same embedding, bit for bit, unless its
/// principal moments nearly coincide (docs/parameterisation.md, "Invariance").
/// @return #V x 3 unit vectors with every face positively oriented (det[u_a, u_b, u_c] > 0).
/// @throws InvalidArgument if the mesh is not closed genus 0 (Euler characteristic, boundary),
///         NumericalError if a vertex cannot be placed (does not happen on valid input), or if
///         the landmarks cannot be placed (the staged warp fails and, with on_landmark_flow, the
///         untangling path and the checked flow too; none of the 15 CGAL meshes with 6 far-apart
///         landmarks, docs/parameterisation.md).
Points embed_on_sphere(const mesh::TriMesh& mesh, const EmbedOptions& opts = {}, EmbedStats* stats = nullptr);

/// Further relaxation sweeps of a valid embedding with some vertices held fixed (for instance
/// landmarks moved to their standard positions). Keeps every face positively oriented.
/// @return the number of vertex moves accepted in the last sweep.
int relax_embedding(const mesh::TriMesh& mesh, Points& sphere, const std::vector<int>& fixed, int sweeps,
                    double area_weight = 2.0);

/// Relaxation sweeps with a pull towards targets: before each sweep `update(sphere, targets)`
/// writes #V x 3 targets t_v (unit vectors; it returns false to stop), and each free vertex then
/// moves to lower its star's energy above plus weight * S_v * |p - t_v|^2 / L_v^2, S_v the surface
/// area of its star and L_v the mean chord of its ring (so `weight` 1 makes a displacement of one
/// ring length cost an eighth of the star's energy at rest, 8 S_v with
/// the default theta). Moves keep every face positively
/// oriented (the barrier), so targets that are not a valid embedding are only approached.
/// `update` gets the current embedding (`sphere` itself is written on return); a row it leaves
/// unwritten holds the vertex where it is at the sweep's start.
/// Serial and deterministic; cost O(#V) per sweep (30-50 ms for 19-28k vertices).
/// @return the sweeps run. @throws InvalidArgument (topology, sizes, a fixed id out of range,
///         negative sweeps or weight, area_weight negative or not finite, targets of the wrong
///         size or not finite).
int relax_towards(const mesh::TriMesh& mesh, Points& sphere, const std::vector<int>& fixed, int sweeps, double weight,
                  const std::function<bool(const Points&, Points&)>& update, double area_weight = 2.0);

/// Repair a few negatively oriented faces (for instance after a smooth warp of a valid embedding
/// has tipped over thin slivers): each free vertex of such a face moves to the centroid of its
/// star's kernel, for up to `max_rounds` rounds. @return the number of faces still not positive.
int untangle_embedding(const mesh::TriMesh& mesh, Points& sphere, const std::vector<int>& fixed, int max_rounds = 20);

/// The energy above for a given embedding, divided by the surface area (infinity if any face is
/// not positively oriented).
double embedding_energy(const mesh::TriMesh& mesh, const Points& sphere, double area_weight = 2.0);

}  // namespace atlas::param

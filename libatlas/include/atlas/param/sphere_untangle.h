#pragma once
/// Untangling a spherical triangulation: move the free vertices of a triangulated sphere whose
/// vertices lie on S^2 until every face is positively oriented (det[u_a, u_b, u_c] > 0), with some
/// vertices (landmarks) held exactly where they are.
///
/// Method (Garanzha, Kaporin, Kudryavtseva, Protais, Ray, Sokolov, "Foldover-free maps in 50 lines
/// of code", SIGGRAPH 2021), on the sphere: every face compares its chord triangle with a
/// reference triangle (UntangleOptions::shapes), through D = det[u_a, u_b, u_c] / det_ref
/// (signed area ratio) and T = ||J||_F^2 (J: reference edges -> chord edges), and the energy
///   E_eps = sum_f A_f [ (1 - theta) T / chi(D, eps) + theta (D^2 + 1) / chi(D, eps) ],
///   chi(D, eps) = (D + sqrt(eps^2 + D^2)) / 2,
/// is finite for tangled faces (chi > 0 for eps > 0) and, as eps -> 0, becomes a barrier that
/// keeps D > 0. L-BFGS minimises E_eps over tangent-plane coordinates of the free vertices; after
/// each minimisation (or as soon as no face is tipped over) eps is lowered by the paper's rule (eps_new = 2 sqrt(mu (mu - D_min)),
/// mu = (1 - sigma) chi(D_min, eps), sigma the relative decrease of E) until no face is flipped.
/// Not a guarantee in general (an untangled layout with the held vertices may not exist for the
/// given connectivity), but on a layout that a diffeomorphism of S^2 maps from a valid one it is
/// the robust step: the continuous map is one-to-one, only straight-edged faces disagree with it.
#include <vector>

#include "atlas/core/types.h"

namespace atlas::param {

struct UntangleOptions {
  /// The reference shapes: `Uniform`, equal equilateral triangles of area 4 pi / #F (well
  /// conditioned: the robust choice after a large deformation; it moves more of the mesh), or
  /// `Layout`, the reference layout's own triangles (keeps a nearly valid layout as it is, but
  /// its thin triangles make the problem stiff: on CGAL's camel sent to armadillo's landmark layout
  /// it left hundreds of its 1342 tipped-over faces after 100 rounds, where Uniform untangled all).
  enum class Shapes { Uniform, Layout };
  Shapes shapes = Shapes::Uniform;
  double theta = 0.5;     ///< weight of the area term against the shape term
  int max_outer = 1000;   ///< eps updates at most
  int max_inner = 1000;   ///< L-BFGS iterations per eps
  int max_iterations = 100000;  ///< L-BFGS iterations in all (about 2 minutes on 40k vertices)
  /// An eps's minimisation ends when a step lowers E by less than this fraction of it. Measured:
  /// on the planted tangle of tests/unit/sphere_untangle_test.cpp (109 faces) 1e-10 took 63,500
  /// iterations, 1e-7 18,700 (19,000 with sphere::tangent_frame's charts), 1e-5 4,900; on CGAL's camel sent to armadillo's layout (1342 faces)
  /// 1e-10 took 57,000 (55 s), 1e-8 43,500 (42 s), 1e-7 29,800 (28 s), and 1e-5 failed (the
  /// tangle grew to 4123 faces while eps fell too fast).
  double inner_tol = 1e-7;
  int memory = 8;         ///< L-BFGS pairs kept
  int rings = 8;          ///< the free vertices within this many rings of a tipped-over face move
};

struct UntangleStats {
  int flipped_before = 0, flipped_after = 0;  ///< faces with det <= 0
  int outer = 0, iterations = 0;              ///< eps updates, L-BFGS iterations in all
  int moved = 0;                              ///< free vertices in the region that moved
  double min_ratio = 0;                       ///< smallest D after (> 0 on success)
};

/// @param F         #F x 3 faces of a closed triangulated sphere (consistently oriented)
/// @param U         #V x 3 unit vectors (in: possibly tangled; out: every face positive on success)
/// @param fixed     vertices that do not move (landmarks); their rows are kept bit for bit
/// @param reference #V x 3 a layout whose faces are all positively oriented (for instance U
///                  before a warp; with Shapes::Layout its triangles are the reference shapes)
/// Cost: O(#F) per L-BFGS iteration; hundreds to a few thousand iterations.
/// @return the statistics; flipped_after == 0 is success (nothing is thrown for a failure: the
///         caller decides). @throws InvalidArgument on mismatched sizes or a reference with a
///         face that is not positively oriented.
UntangleStats untangle_on_sphere(const Faces& F, Points& U, const std::vector<int>& fixed, const Points& reference,
                                 const UntangleOptions& opts = {});

struct RelaxStats {
  int iterations = 0;
  double energy_before = 0, energy_after = 0;  ///< E / (4 pi) (>= 2: equality for a similarity)
};

/// After untangling: L-BFGS on the same energy with eps -> 0 (every accepted step keeps every face
/// positively oriented), the reference shapes being the surface's triangles scaled to the
/// sphere's area 4 pi; so it spreads area and shape distortion over the whole sphere, which local
/// relaxation sweeps do slowly.
/// @param F, U, fixed as untangle_on_sphere; U must have no tipped-over face (InvalidArgument)
/// @param surface #V x 3 the mesh's vertex positions (a degenerate surface triangle is compared
///                with an equilateral one of the mean area)
/// @param theta    the area term's weight: 0.9 (measured on CGAL's armadillo, untangled after a
///                 flow: mean |log area ratio| 0.41 before, 0.219 after 2000 iterations at 0.9,
///                 0.546 at 0.5, which trades area for angles)
/// Cost: O(#F) per iteration, at most max_iterations.
RelaxStats relax_towards_surface(const Faces& F, Points& U, const std::vector<int>& fixed, const Points& surface,
                                 int max_iterations = 2000, double theta = 0.9);

/// The energy E_eps above at U (with opts.shapes and opts.theta) and its gradient with respect
/// to each vertex position (#V x 3, the full 3-d gradient of the function of U's rows; the
/// untangling uses its tangential part). For tests (finite-difference check) and diagnostics.
double untangle_energy(const Faces& F, const Points& U, const Points& reference, double eps,
                       const UntangleOptions& opts = {}, Points* gradient = nullptr);

}  // namespace atlas::param

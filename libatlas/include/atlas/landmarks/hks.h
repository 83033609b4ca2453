#pragma once
/// Automatic landmarks: the heat kernel signature (Sun, Ovsjanikov & Guibas 2009) and its local
/// maxima, which sit on the tips of protrusions (limbs, head, tail). The paper's sec. 3.4 and
/// ../shared/reference/algorithms.md (k).
///
/// heat_kernel_signature: HKS(x, t) = sum_i exp(-lambda_i t) phi_i(x)^2 over a Laplace spectrum of
/// the mesh scaled to unit area (mesh/laplace_beltrami.h), so t is scale-normalised: the same
/// shape at any size gives the same signature; t = 0.1 (the paper's value on unit-area shapes)
/// sees protrusions of about sqrt(t) ~ 0.3 of the shape's size. Its truncation error relative to
/// the leading term is at most exp(-lambda_{K-1} t) (reported).
///
/// detect_landmarks: the vertices whose HKS is at least that of every vertex within geodesic
/// radius r (Dijkstra on the edges; r = radius x sqrt(area)), strongest first, at most `count`;
/// maxima weaker than `min_relative` x (the strongest maximum's excess over the mean HKS) above
/// the mean are dropped as noise. Cost: one Laplace spectrum (about 1 s for 20k vertices, K = 100),
/// then O(#V) for the signature and a bounded Dijkstra per 1-ring maximum.
/// Errors: as laplace_spectrum; NumericalError when the eigen-solver does not converge.
#include <string>
#include <vector>

#include "atlas/mesh/laplace_beltrami.h"
#include "atlas/mesh/tri_mesh.h"

namespace atlas::landmarks {

/// #V values; `t` in unit-area time units. @throws InvalidArgument (t <= 0, empty spectrum).
Eigen::VectorXd heat_kernel_signature(const mesh::LaplaceSpectrum& spectrum, double t);

struct DetectOptions {
  /// K of the spectrum: 50 keeps the truncation exp(-lambda_49 t) below 1e-24 at t = 0.1 (about 6e-6
  /// at the descriptor's t = 0.02) and gave the same landmarks and matches on TOSCA as 100, at a
  /// third of the time (docs/landmarks.md)
  int eigenpairs = 50;
  double time = 0.1;           ///< t of the HKS (unit area)
  double radius = 0.1;         ///< r / sqrt(area) of the maximum filter
  int count = 10;              ///< at most this many landmarks (strongest first); 0 = all maxima
  double min_relative = 0.02;  ///< drop maxima below mean + min_relative x (strongest - mean)
};

struct DetectedLandmarks {
  std::vector<int> vertices;        ///< strongest first
  std::vector<double> hks;          ///< their signature values
  Eigen::VectorXd signature;        ///< HKS at every vertex (#V)
  mesh::LaplaceSpectrum spectrum;   ///< what it was computed from
  double truncation = 0;            ///< exp(-lambda_{K-1} t)
};

/// @throws InvalidArgument (bad options), NumericalError (the eigen-solver did not converge).
DetectedLandmarks detect_landmarks(const mesh::TriMesh& mesh, const DetectOptions& opts = {});

/// Geodesic distances along the edges (Dijkstra) from `source` to every vertex, +inf beyond
/// `limit` (mesh units). Overestimates the surface geodesic by a few percent on irregular meshes.
Eigen::VectorXd edge_distances(const mesh::TriMesh& mesh, int source, double limit);

}  // namespace atlas::landmarks

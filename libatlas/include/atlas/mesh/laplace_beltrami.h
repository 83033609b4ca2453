#pragma once
/// The smallest eigenpairs of the Laplace-Beltrami operator of a triangle mesh.
///
/// laplace_spectrum: the K smallest eigenpairs of S phi = lambda M phi (S the cotangent stiffness,
/// M the lumped mass: mesh/cotan_laplacian.h) on the mesh scaled to unit
/// area (so eigenvalues are scale invariant; a unit-area sphere has lambda = 4 pi l (l + 1) with
/// multiplicity 2l + 1). Spectra's generalised shift-invert Lanczos (SymGEigsShiftSolver,
/// ShiftInvert mode) on (S - sigma M)^-1 M with sigma = `shift` < 0 (S - sigma M is then positive
/// definite: a sparse Cholesky factorisation), ncv = min(#V, 2K + 1) Lanczos vectors, tolerance
/// 1e-10 relative. Eigenvectors are M-orthonormal (Phi^T M Phi = I, M of the unit-area mesh).
/// Cost: one factorisation O(#V^1.5) plus O(#V ncv^2) per restart; a 20k-vertex mesh with K = 100
/// takes about a second. Errors: InvalidArgument (K out of range, empty mesh, shift >= 0),
/// NumericalError (a degenerate mesh whose factorisation fails); a solver that does not converge
/// is reported in the result (converged = false, with Spectra's status), not thrown.
/// (Dense Eigen types only: the sparse operator is in its own header, so the many users of the
/// spectrum do not compile Eigen/Sparse.)
#include <string>

#include <Eigen/Core>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

struct LaplaceSpectrum {
  Eigen::VectorXd values;   ///< K eigenvalues, ascending (the first ~0: constants)
  Eigen::MatrixXd vectors;  ///< #V x K, M-orthonormal on the unit-area mesh
  double area = 0;          ///< the mesh's area before scaling
  double shift = 0;         ///< sigma used
  bool converged = false;
  int iterations = 0;       ///< Lanczos restarts
  std::string status;       ///< "converged", or why not
};

/// @param k      number of eigenpairs, 1 <= k < #V
/// @param shift  sigma < 0 [unit-area eigenvalue units]; the default is below the 0 eigenvalue and
///               far from lambda_1 (>= about 25 for shapes of unit area)
LaplaceSpectrum laplace_spectrum(const TriMesh& mesh, int k, double shift = -0.01);

}  // namespace atlas::mesh

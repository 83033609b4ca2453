#pragma once
/// The cotangent Laplacian of a triangle mesh: the stiffness S (#V x #V, sparse, symmetric
/// positive semi-definite, S_ij = -(cot a_ij + cot b_ij)/2 on edges, rows summing to 0;
/// dimensionless, so unchanged by scaling the mesh) and the lumped mass M (#V, a third of the area
/// of the faces around each vertex; area units). Cost O(#F). Obtuse faces give negative
/// off-diagonal weights; S stays PSD. Its eigenpairs: mesh/laplace_beltrami.h.
#include <Eigen/Sparse>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

struct CotanLaplacian {
  Eigen::SparseMatrix<double> stiffness;  ///< S, #V x #V
  Eigen::VectorXd mass;                   ///< diagonal of the lumped M, #V
  double area = 0;                        ///< total area (sum of mass)
};

/// @throws InvalidArgument for an empty mesh or a face index out of range.
CotanLaplacian cotan_laplacian(const TriMesh& mesh);

}  // namespace atlas::mesh

#pragma once
/// Common value-type aliases. Storage convention: one row per vertex, sample or grid node;
/// all indices 0-based; double precision everywhere (see docs/conventions.md).
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products on Vec3

namespace atlas {

/// #N x 3 points (mesh vertices, grid surface samples, q-map values, Cartesian tangent vectors).
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F x 3 triangle vertex indices, counter-clockwise seen from outside for a well-oriented mesh.
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// 3 x 3 rotation matrix acting on column vectors: y = R x.
using Rotation = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

}  // namespace atlas

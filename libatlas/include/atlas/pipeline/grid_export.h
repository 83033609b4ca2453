#pragma once
/// Grid surfaces written as meshes for viewing: the closed grid triangulation
/// (sphere::grid_triangulation) with per-vertex colours that encode the parameter point on S^2, so
/// that corresponding points of two registered surfaces (or of the surfaces along a geodesic)
/// have the same colour. PLY files, written atomically.
#include <string>
#include <vector>

#include "atlas/mesh/tri_mesh.h"
#include "atlas/sphere/grid.h"

namespace atlas::pipeline {

/// Colour of every vertex of the grid mesh (#N + 2): RGB from the unit vector, (1 + s) / 2.
mesh::VertexColors node_colours(const sphere::Grid& grid);

/// The files write_registered_pair writes (to check them before the work: core/file_util.h).
std::vector<std::string> registered_pair_files(const std::string& dir);
/// The files write_path writes for a path of `surfaces` surfaces.
std::vector<std::string> path_files(const std::string& dir, int surfaces);

/// DIR/fixed.ply and DIR/moving_registered.ply (DIR is created). @throws IoError.
void write_registered_pair(const std::string& dir, const sphere::Grid& grid, const Points& fixed,
                           const Points& registered);

/// Grid surfaces (#N x 3 each) as coloured PLY meshes, surfaces[k] to files[k]. @throws IoError.
void write_surfaces(const sphere::Grid& grid, const std::vector<Points>& surfaces, const std::vector<std::string>& files);

/// DIR/path_00.ply ... DIR/path_TT.ply, one per surface (DIR is created). @throws IoError.
void write_path(const std::string& dir, const sphere::Grid& grid, const std::vector<Points>& path);

}  // namespace atlas::pipeline

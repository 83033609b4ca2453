#pragma once
/// Reading and writing triangle meshes.
///
/// Formats by file extension (case-insensitive):
///  - .off  read and written here: ASCII OFF with `#` comments anywhere, CRLF or LF line ends,
///          counts on the header line or the next, extra per-vertex or per-face values ignored,
///          polygons fan-triangulated. Coordinates are read exactly (double); written with 17
///          significant digits so a round trip is bit-exact.
///  - .obj, .ply, .stl  read through OpenMesh's readers (into a polygon soup, so non-manifold
///          input is kept as it is for validation); .ply written through OpenMesh, optionally
///          with per-vertex colours.
/// Errors: every problem throws atlas::IoError whose message starts with the path and names the
/// problem (missing file, empty file, not an OFF file, truncated, face index out of range, ...).
/// Writes are atomic: the file is written under a temporary name in the same folder and renamed.
#include <string>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh {

/// Read a mesh; the format is chosen by extension. @throws IoError.
TriMesh read_mesh(const std::string& path);

/// Write a mesh (.off or .ply). @throws IoError (unknown extension, cannot write).
void write_mesh(const std::string& path, const TriMesh& mesh);

/// Write a .ply mesh with per-vertex colours (#V x 3, 0..255). @throws IoError, InvalidArgument.
void write_ply_colored(const std::string& path, const TriMesh& mesh, const VertexColors& colors);

/// Parse OFF text held in memory; `name` is used in error messages. @throws IoError.
TriMesh parse_off(const std::string& text, const std::string& name);

/// OFF text for a mesh, coordinates with 17 significant digits.
std::string format_off(const TriMesh& mesh);

}  // namespace atlas::mesh

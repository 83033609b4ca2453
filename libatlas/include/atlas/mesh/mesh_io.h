#pragma once
/// Reading and writing triangle meshes.
///
/// Formats by file extension (case-insensitive), all read by our own parsers into a polygon soup
/// (non-manifold input is kept as it is for validation), coordinates as exact doubles:
///  - .off  ASCII OFF with `#` comments anywhere, CRLF or LF line ends, counts on the header line
///          or the next, extra per-vertex or per-face values ignored. NaN/Inf coordinates are kept
///          (the validator reports them). Written with 17 significant digits: round trips are exact.
///  - .ply  ASCII, binary_little_endian and binary_big_endian 1.0 with a strict header; x/y/z of
///          element `vertex` (any scalar type, other properties skipped), the `vertex_indices` (or
///          `vertex_index`) list of element `face`; other elements are skipped. Written through
///          OpenMesh (ASCII, 17 digits), optionally with per-vertex colours.
///  - .obj  `v x y z [w ...]` and `f` with `i`, `i/t`, `i//n`, `i/t/n` corners, negative (relative)
///          indices; every other statement is ignored.
///  - .stl  ASCII (`solid`/`facet normal`/`outer loop`/3 `vertex`/`endloop`/`endfacet`/`endsolid`)
///          or binary (chosen when the size is exactly 84 + 50 n, even if the header says "solid");
///          vertices with identical coordinates are welded and facets that then repeat a vertex
///          are dropped.
/// Polygons are fan-triangulated. A leading UTF-8 BOM is skipped. Non-finite coordinates (OBJ,
/// PLY, STL) and any |coordinate| > 1e30 (all formats; products of lengths and areas must stay
/// finite) are errors. Counts in headers are checked against the file size before anything is
/// allocated from them; reading is linear (STL welding O(n log n)) on any input.
/// Errors: every problem throws atlas::IoError whose message starts with the path and names the
/// problem, with the line number for text formats (missing file, empty file, not an OFF file,
/// truncated, face index out of range, ...); never a crash or another exception type.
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

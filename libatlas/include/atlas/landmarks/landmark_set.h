#pragma once
/// Landmarks: a few named, corresponding points per shape (limb tips, head, ...).
///
/// File format (UTF-8 text, one landmark per line; see docs/conventions.md):
///   # a comment line
///   1234            # nose        <- a vertex index (0-based)
///   0.12 -0.5 0.33  # left_paw    <- a point x y z, snapped to the nearest mesh vertex
///   0.12 0.5 0.33   # right_paw
///   pair left_paw right_paw       <- a left/right mirror pair, by landmark names
/// The text after `#` on a landmark line is its name (optional, trimmed). Blank lines and
/// lines that hold only a comment are ignored. `pair A B` lines may come anywhere; they declare
/// which landmarks are each other's mirror images (symmetry analysis needs them); a landmark is in
/// at most one pair, and unpaired landmarks lie on the plane of symmetry.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::landmarks {

/// One line of a landmark file, before it is resolved against a mesh.
struct LandmarkEntry {
  int line = 0;                 ///< 1-based line number in the file
  std::optional<long long> index;  ///< vertex index, when the line gives one
  std::optional<Vec3> point;    ///< x y z, when the line gives a point
  std::string name;             ///< "" when unnamed
};

/// A landmark resolved on a mesh.
struct Landmark {
  int vertex = -1;              ///< vertex index in the mesh (0-based)
  std::string name;
  Vec3 position = Vec3::Zero(); ///< the vertex position
  double snap_distance = 0.0;   ///< distance from the given point to the vertex (0 for indices)
  bool snapped = false;         ///< true when the file gave a point
};

/// A `pair A B` line before it is resolved against the landmark names.
struct PairEntry {
  int line = 0;
  std::string a, b;
};

/// The content of a landmark file.
struct LandmarkText {
  std::vector<LandmarkEntry> entries;
  std::vector<PairEntry> pairs;
};

struct LandmarkSet {
  std::string source;           ///< file name, for messages
  std::vector<Landmark> items;
  std::vector<std::pair<int, int>> mirror_pairs;  ///< left/right pairs (indices into items), in file order
  int size() const { return static_cast<int>(items.size()); }
  std::vector<int> vertices() const;
  std::vector<std::string> names() const;
};

/// Parse landmark text. @throws IoError naming `source` and the line on malformed content.
LandmarkText parse_landmarks(const std::string& text, const std::string& source);

/// A point landmark farther from every vertex than the mesh's longest edge plus this fraction of
/// its bounding-box diagonal is not on the mesh (an error, not a snap).
inline constexpr double kSnapDiagonalFraction = 0.05;

/// Resolve entries on a mesh: indices checked against #V, points snapped to the nearest vertex,
/// pairs resolved by name. Validates: at least `min_count` landmarks [3], every index in range,
/// all vertices distinct, non-empty names distinct, finite coordinates, every point on the mesh
/// (see kSnapDiagonalFraction); every pair names two different landmarks that exist
/// (with unique names) and are in no other pair. @throws IoError naming `source`, the line and
/// the problem. Cost: O(n * #V) for n point landmarks.
LandmarkSet resolve_landmarks(const LandmarkText& text, const mesh::TriMesh& mesh, const std::string& source,
                              int min_count = 3);

/// read_file + parse_landmarks + resolve_landmarks.
LandmarkSet read_landmarks(const std::string& path, const mesh::TriMesh& mesh, int min_count = 3);

/// Write a landmark file (vertex indices with names, then the pairs). Atomic. @throws IoError.
void write_landmarks(const std::string& path, const LandmarkSet& set);

/// Check that the landmark sets of one collection agree: the same count, the same names in the
/// same order, and the same mirror pairs. @throws InvalidArgument naming the first set that
/// disagrees and how.
void check_collection(const std::vector<LandmarkSet>& sets);

}  // namespace atlas::landmarks

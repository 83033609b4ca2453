#pragma once
// Private to the mesh module: the OBJ, PLY and STL readers behind read_mesh and the helpers they
// share (BOM skip, line cursor, coordinate checks, a polygon-soup builder).
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh::io_detail {

/// Largest accepted |coordinate|. The mesh checks and the normalisation multiply up to four
/// coordinates (the norm of a cross product squares an area): 1e120 stays far below DBL_MAX
/// (~1.8e308); at 1e77 and above such products overflow to inf.
inline constexpr double kMaxCoordinate = 1e30;

/// text without a leading UTF-8 byte order mark (EF BB BF).
std::string_view skip_bom(std::string_view text);

/// One line of text: 1-based number, content without its LF or CRLF line end.
struct TextLine {
  int number = 0;
  std::string_view text;
};

/// Walks the lines of a text in order (linear time); offset() is where the next line starts.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, int first_number = 1) : text_(text), number_(first_number - 1) {}
  /// The next line; false at the end of the text.
  bool next(TextLine& line);
  size_t offset() const { return pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int number_;
};

/// "line 12: " or "" for line 0 (no line known, e.g. binary data).
std::string at_line(int line);

/// 's' for messages: at most 20 characters, unprintable ones as '?'.
std::string quoted(std::string_view s);

/// Case-insensitive ASCII comparison of a token with a lower-case keyword.
bool keyword_is(std::string_view token, std::string_view lower);

/// Whether all three coordinates are finite (or nonfinite_ok: OFF leaves NaN/Inf to the validator)
/// and no larger in magnitude than kMaxCoordinate.
inline bool point_ok(const double* p, bool nonfinite_ok = false) {
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(p[k])) {
      if (!nonfinite_ok) return false;
    } else if (p[k] > kMaxCoordinate || p[k] < -kMaxCoordinate) {
      return false;
    }
  }
  return true;
}
/// Throws the IoError for a point that fails point_ok, naming `what` (e.g. "vertex 12").
[[noreturn]] void throw_bad_point(const std::string& path, const double* p, int line, const std::string& what,
                                  bool nonfinite_ok = false);

/// Collects vertices and polygons as read, then checks face sizes and indices against the final
/// vertex count (elements may come in any order) and fan-triangulates.
class SoupBuilder {
 public:
  explicit SoupBuilder(const std::string& path) : path_(path) {}
  void reserve_vertices(size_t n) { points_.reserve(3 * n); }
  /// Checks the point (point_ok) and appends it as vertex vertex_count().
  void add_vertex(const double* p, int line);
  long long vertex_count() const { return static_cast<long long>(points_.size() / 3); }
  /// Starts face face_count(); its corners follow with add_corner.
  void begin_face(int line);
  void add_corner(long long v) { corners_.push_back(v); }
  /// A format that numbers vertices from 1 (OBJ): an out-of-range index is reported as the file wrote it.
  void set_one_based(bool on) { one_based_ = on; }
  long long face_count() const { return static_cast<long long>(face_start_.size()); }
  /// @throws IoError for a face with fewer than 3 corners or an out-of-range index.
  TriMesh finish() const;

 private:
  const std::string& path_;
  std::vector<double> points_;
  std::vector<long long> corners_;
  std::vector<size_t> face_start_;
  std::vector<int> face_line_;
  bool one_based_ = false;
};

/// The readers: `bytes` is the whole file (not empty), `path` names it in errors. @throws IoError.
TriMesh read_ply(std::string_view bytes, const std::string& path);
TriMesh read_obj(std::string_view bytes, const std::string& path);
TriMesh read_stl(std::string_view bytes, const std::string& path);

}  // namespace atlas::mesh::io_detail

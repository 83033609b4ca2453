// Wavefront OBJ reader: `v` and `f` statements only (exact doubles, line-numbered errors).
#include <string>
#include <string_view>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/text_parse.h"
#include "mesh_formats.h"

namespace atlas::mesh::io_detail {
namespace obj_impl {
namespace {

// The vertex part of a face corner `i`, `i/t`, `i//n` or `i/t/n`; false when malformed.
bool corner_vertex(std::string_view tok, long long& v) {
  const size_t s1 = tok.find('/');
  if (s1 == std::string_view::npos) return text::parse_int(tok, v) && v != 0;
  std::string_view rest = tok.substr(s1 + 1);
  const size_t s2 = rest.find('/');
  std::string_view t = rest.substr(0, s2), n = s2 == std::string_view::npos ? std::string_view() : rest.substr(s2 + 1);
  if (n.find('/') != std::string_view::npos) return false;
  long long ignored;
  if (!t.empty() && !text::parse_int(t, ignored)) return false;
  if (!n.empty() && !text::parse_int(n, ignored)) return false;
  return text::parse_int(tok.substr(0, s1), v) && v != 0;
}

}  // namespace
}  // namespace obj_impl

TriMesh read_obj(std::string_view bytes, const std::string& path) {
  if (bytes.find('\0') != std::string_view::npos) throw IoError(path, "not an OBJ text file (binary data)");
  SoupBuilder soup(path);
  soup.set_one_based(true);
  LineCursor lines(skip_bom(bytes));
  TextLine line;
  bool any = false;
  while (lines.next(line)) {
    std::string_view s = line.text;
    if (const size_t hash = s.find('#'); hash != std::string_view::npos) s = s.substr(0, hash);
    const std::vector<std::string_view> t = text::split_ws(s);
    if (t.empty()) continue;
    if (t[0] == "v") {
      any = true;
      const auto what = [&] { return "vertex " + std::to_string(soup.vertex_count()); };
      if (t.size() < 4)
        throw IoError(path,
                      at_line(line.number) + what() + " needs 3 coordinates, found " + std::to_string(t.size() - 1));
      double p[3];
      for (int k = 0; k < 3; ++k)
        if (!text::parse_double(t[k + 1], p[k]))
          throw IoError(path, at_line(line.number) + what() + " has an invalid coordinate " + quoted(t[k + 1]));
      soup.add_vertex(p, line.number);  // a 4th value (w) or vertex colours are ignored
    } else if (t[0] == "f") {
      any = true;
      const long long nv = soup.vertex_count();
      const long long f = soup.face_count();
      soup.begin_face(line.number);
      for (size_t k = 1; k < t.size(); ++k) {
        long long v = 0;
        if (!obj_impl::corner_vertex(t[k], v))
          throw IoError(path, at_line(line.number) + "face " + std::to_string(f) + " has an invalid vertex reference " +
                                  quoted(t[k]));
        if (v < 0 && nv + v < 0)  // negative: relative to the vertices read so far
          throw IoError(path, at_line(line.number) + "face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                                  ", more than the " + std::to_string(nv) + " vertices read before it");
        soup.add_corner(v > 0 ? v - 1 : nv + v);
      }
    }
    // vn, vt, g, o, s, usemtl, mtllib, l, p and other statements carry nothing we read
  }
  if (!any) throw IoError(path, "not an OBJ file (no 'v' or 'f' lines)");
  return soup.finish();
}

}  // namespace atlas::mesh::io_detail

// STL reader: ASCII (strict facet structure, line-numbered errors) and binary (size must match the
// facet count); the triangle soup is welded into an indexed mesh.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/text_parse.h"
#include "mesh_formats.h"

namespace atlas::mesh::io_detail {
namespace stl_impl {
namespace {

// Corners in facet order (3 per facet, x y z each); -0 is stored as +0 so that welding by value
// and by bits agree.
void push_corner(std::vector<double>& c, const double* p) {
  for (int k = 0; k < 3; ++k) c.push_back(p[k] == 0 ? 0.0 : p[k]);
}

// Welds corners with identical coordinates into one vertex (numbered by first appearance) and
// drops facets that then repeat a vertex, as OpenMesh's STL reader did. Sorting keeps it
// O(n log n) whatever the coordinates are.
TriMesh weld(const std::vector<double>& c, const std::string& path) {
  const size_t n = c.size() / 3;
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  const auto less = [&](size_t a, size_t b) {
    for (int k = 0; k < 3; ++k)
      if (c[3 * a + k] != c[3 * b + k]) return c[3 * a + k] < c[3 * b + k];
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<size_t> first(n);  // the first corner with the same coordinates
  for (size_t i = 0; i < n; ++i) {
    const size_t a = order[i];
    const bool same = i > 0 && std::equal(&c[3 * a], &c[3 * a] + 3, &c[3 * order[i - 1]]);
    first[a] = same ? first[order[i - 1]] : a;
  }
  std::vector<int> id(n, -1);
  int nv = 0;
  for (size_t a = 0; a < n; ++a) {
    if (first[a] == a) {
      if (nv == INT32_MAX) throw IoError(path, "too many vertices");
      id[a] = nv++;
    } else {
      id[a] = id[first[a]];
    }
  }
  TriMesh m;
  m.V.resize(nv, 3);
  for (size_t a = 0; a < n; ++a)
    if (first[a] == a)
      for (int k = 0; k < 3; ++k) m.V(id[a], k) = c[3 * a + k];
  size_t kept = 0;
  for (size_t f = 0; f < n / 3; ++f) {
    const int a = id[3 * f], b = id[3 * f + 1], d = id[3 * f + 2];
    if (a != b && b != d && a != d) ++kept;
  }
  m.F.resize(static_cast<Eigen::Index>(kept), 3);
  Eigen::Index t = 0;
  for (size_t f = 0; f < n / 3; ++f) {
    const int a = id[3 * f], b = id[3 * f + 1], d = id[3 * f + 2];
    if (a != b && b != d && a != d) m.F.row(t++) << a, b, d;
  }
  return m;
}

TriMesh read_binary(std::string_view bytes, std::uint32_t n, const std::string& path) {
  std::vector<double> corners;
  corners.reserve(9 * static_cast<size_t>(n));  // n * 50 bytes are there (checked by the caller)
  for (std::uint32_t f = 0; f < n; ++f) {
    const char* q = bytes.data() + 84 + 50 * static_cast<size_t>(f) + 12;  // skip the normal
    for (int v = 0; v < 3; ++v) {
      double p[3];
      for (int k = 0; k < 3; ++k) {
        std::uint32_t u;
        std::memcpy(&u, q + 12 * v + 4 * k, 4);
        if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap32(u);
        p[k] = std::bit_cast<float>(u);
      }
      if (!point_ok(p)) throw_bad_point(path, p, 0, "facet " + std::to_string(f) + " vertex " + std::to_string(v));
      push_corner(corners, p);
    }
  }
  return weld(corners, path);
}

TriMesh read_ascii(std::string_view text, const std::string& path) {
  enum class Want { solid, facet, outer, vertex, endloop, endfacet, next_solid };
  Want want = Want::solid;
  std::vector<double> corners;
  long long facets = 0;
  int corner = 0;
  LineCursor lines(text);
  TextLine line;
  const auto bad = [&](const char* expected, std::string_view found) {
    return IoError(path, at_line(line.number) + "expected " + expected +
                             (want == Want::solid ? "" : " (facet " + std::to_string(facets) + ")") + ", found " +
                             quoted(found));
  };
  while (lines.next(line)) {
    const std::vector<std::string_view> t = text::split_ws(line.text);
    if (t.empty()) continue;
    const std::string_view kw = t[0];
    switch (want) {
      case Want::solid:
      case Want::next_solid:
        if (!keyword_is(kw, "solid")) throw bad("'solid'", line.text);
        want = Want::facet;
        break;
      case Want::facet:
        if (keyword_is(kw, "endsolid")) {
          want = Want::next_solid;  // files that concatenate several solids are common
        } else if (keyword_is(kw, "facet")) {
          if (t.size() != 5 || !keyword_is(t[1], "normal")) throw bad("'facet normal nx ny nz'", line.text);
          want = Want::outer;
        } else {
          throw bad("'facet' or 'endsolid'", line.text);
        }
        break;
      case Want::outer:
        if (t.size() != 2 || !keyword_is(kw, "outer") || !keyword_is(t[1], "loop"))
          throw bad("'outer loop'", line.text);
        want = Want::vertex;
        corner = 0;
        break;
      case Want::vertex: {
        if (t.size() != 4 || !keyword_is(kw, "vertex")) throw bad("'vertex x y z'", line.text);
        double p[3];
        for (int k = 0; k < 3; ++k)
          if (!text::parse_double(t[k + 1], p[k]))
            throw IoError(path, at_line(line.number) + "facet " + std::to_string(facets) + " vertex " +
                                    std::to_string(corner) + " has an invalid coordinate " + quoted(t[k + 1]));
        if (!point_ok(p))
          throw_bad_point(path, p, line.number,
                          "facet " + std::to_string(facets) + " vertex " + std::to_string(corner));
        push_corner(corners, p);
        if (++corner == 3) want = Want::endloop;
        break;
      }
      case Want::endloop:
        if (t.size() != 1 || !keyword_is(kw, "endloop")) throw bad("'endloop'", line.text);
        want = Want::endfacet;
        break;
      case Want::endfacet:
        if (t.size() != 1 || !keyword_is(kw, "endfacet")) throw bad("'endfacet'", line.text);
        want = Want::facet;
        ++facets;
        break;
    }
  }
  if (want == Want::solid) throw IoError(path, "empty file (only blank lines)");
  if (want == Want::facet)
    throw IoError(path, "truncated ASCII STL: no 'endsolid' (after facet " + std::to_string(facets) + ")");
  if (want != Want::next_solid)
    throw IoError(path, "truncated ASCII STL: no 'endsolid' (facet " + std::to_string(facets) + " incomplete)");
  return weld(corners, path);
}

}  // namespace
}  // namespace stl_impl

TriMesh read_stl(std::string_view bytes, const std::string& path) {
  // Binary when the size is exactly what the facet count at byte 80 implies, even if the header
  // begins with "solid" (many binary writers put it there); else ASCII when it begins with "solid".
  std::uint32_t n = 0;
  if (bytes.size() >= 84) {
    std::memcpy(&n, bytes.data() + 80, 4);
    if constexpr (std::endian::native == std::endian::big) n = __builtin_bswap32(n);
    if (84 + 50ull * n == bytes.size()) return stl_impl::read_binary(bytes, n, path);
  }
  const std::string_view text = skip_bom(bytes);
  const std::string_view head = text::trim(text.substr(0, std::min<size_t>(text.size(), 64)));
  if (head.size() >= 5 && keyword_is(head.substr(0, 5), "solid")) {
    if (text.find('\0') != std::string_view::npos)
      throw IoError(path,
                    "malformed STL: starts with 'solid' but contains binary data and its size does not match "
                    "a binary STL");
    return stl_impl::read_ascii(text, path);
  }
  if (bytes.size() < 84)
    throw IoError(path,
                  "not an STL file (does not start with 'solid' and is shorter than a binary STL's 84-byte header)");
  throw IoError(path, "malformed binary STL: " + std::to_string(n) + " facets declared, file size " +
                          std::to_string(bytes.size()) + " bytes does not match");
}

}  // namespace atlas::mesh::io_detail

// PLY reader: strict header, ASCII and binary (either byte order) bodies, every count bounded by
// the bytes that are actually there.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/text_parse.h"
#include "mesh_formats.h"

namespace atlas::mesh::io_detail {
namespace ply_impl {
namespace {

enum class Kind : unsigned char { i8, u8, i16, u16, i32, u32, f32, f64 };

struct TypeName {
  std::string_view name, alias;
  Kind kind;
  int size;
};
constexpr TypeName kTypes[] = {{"char", "int8", Kind::i8, 1},      {"uchar", "uint8", Kind::u8, 1},
                               {"short", "int16", Kind::i16, 2},   {"ushort", "uint16", Kind::u16, 2},
                               {"int", "int32", Kind::i32, 4},     {"uint", "uint32", Kind::u32, 4},
                               {"float", "float32", Kind::f32, 4}, {"double", "float64", Kind::f64, 8}};

const TypeName* find_type(std::string_view s) {
  for (const TypeName& t : kTypes)
    if (s == t.name || s == t.alias) return &t;
  return nullptr;
}

bool is_integer(Kind k) { return k != Kind::f32 && k != Kind::f64; }

struct Property {
  std::string name;
  bool list = false;
  Kind count_kind = Kind::u8;
  int count_size = 0;
  Kind kind = Kind::f32;  // the value type, or the item type of a list
  int size = 0;
  int role = -1;  // 0, 1, 2: x, y, z of a vertex; 3: the corner list of a face; -1: skipped
};

struct Element {
  std::string name;
  long long count = 0;
  int line = 0;
  std::vector<Property> props;
};

enum class Format { ascii, binary_le, binary_be };

struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  size_t body = 0;    // offset of the first body byte
  int body_line = 0;  // its line number (ASCII)
};

std::string_view rtrim(std::string_view s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

Header parse_header(std::string_view text, const std::string& path) {
  LineCursor lines(text);
  TextLine line;
  if (!lines.next(line) || rtrim(line.text) != "ply") throw IoError(path, "not a PLY file (does not start with 'ply')");
  const auto bad = [&](const std::string& what) {
    return IoError(path, "malformed PLY header, line " + std::to_string(line.number) + ": " + what);
  };
  Header h;
  bool have_format = false;
  std::set<std::string> element_names, property_names;  // duplicates are errors (sets: no quadratic scans)
  for (;;) {
    if (!lines.next(line)) throw IoError(path, "malformed PLY: no 'end_header' line");
    const std::vector<std::string_view> t = text::split_ws(line.text);
    if (t.empty()) continue;
    const std::string_view kw = t[0];
    if (kw == "comment" || kw == "obj_info") continue;
    if (kw == "end_header") {
      if (rtrim(line.text) != "end_header") throw bad("unexpected text on the 'end_header' line " + quoted(line.text));
      break;
    }
    if (kw == "format") {
      if (have_format) throw bad("a second 'format' line");
      if (!h.elements.empty()) throw bad("'format' after the first 'element'");
      if (t.size() != 3 || t[2] != "1.0")
        throw bad("expected 'format ascii|binary_little_endian|binary_big_endian 1.0', found " + quoted(line.text));
      if (t[1] == "ascii")
        h.format = Format::ascii;
      else if (t[1] == "binary_little_endian")
        h.format = Format::binary_le;
      else if (t[1] == "binary_big_endian")
        h.format = Format::binary_be;
      else
        throw bad("unknown format " + quoted(t[1]));
      have_format = true;
    } else if (kw == "element") {
      if (!have_format) throw bad("'element' before the 'format' line");
      if (t.size() != 3) throw bad("expected 'element NAME COUNT', found " + quoted(line.text));
      Element e;
      e.name = std::string(t[1]);
      e.line = line.number;
      if (!text::parse_int(t[2], e.count) || e.count < 0)
        throw bad("element '" + e.name + "' has an invalid count " + quoted(t[2]));
      if (!element_names.insert(e.name).second) throw bad("a second element '" + e.name + "'");
      property_names.clear();
      h.elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (h.elements.empty()) throw bad("'property' before any 'element'");
      Property p;
      const TypeName* ty = nullptr;
      if (t.size() >= 2 && t[1] == "list") {
        if (t.size() != 5) throw bad("expected 'property list COUNT_TYPE ITEM_TYPE NAME', found " + quoted(line.text));
        const TypeName* ct = find_type(t[2]);
        if (!ct || !is_integer(ct->kind)) throw bad("invalid list count type " + quoted(t[2]));
        p.list = true;
        p.count_kind = ct->kind;
        p.count_size = ct->size;
        ty = find_type(t[3]);
        p.name = std::string(t[4]);
        if (!ty) throw bad("unknown item type " + quoted(t[3]));
      } else {
        if (t.size() != 3) throw bad("expected 'property TYPE NAME', found " + quoted(line.text));
        ty = find_type(t[1]);
        p.name = std::string(t[2]);
        if (!ty) throw bad("unknown property type " + quoted(t[1]));
      }
      p.kind = ty->kind;
      p.size = ty->size;
      Element& e = h.elements.back();
      if (!property_names.insert(p.name).second)
        throw bad("element '" + e.name + "' has a second property '" + p.name + "'");
      e.props.push_back(std::move(p));
    } else {
      throw bad("unknown keyword " + quoted(kw));
    }
  }
  if (!have_format) throw IoError(path, "malformed PLY header: no 'format' line");
  h.body = lines.offset();
  h.body_line = line.number + 1;
  // Every item takes at least one byte per value (ASCII) or its fixed part (binary): no count may
  // promise more than the file holds, so nothing below allocates from an unchecked count.
  size_t remaining = text.size() - h.body;
  for (const Element& e : h.elements) {
    if (e.count == 0) continue;
    if (e.props.empty())
      throw IoError(path, "malformed PLY header, line " + std::to_string(e.line) + ": element '" + e.name + "' has " +
                              std::to_string(e.count) + " items but no properties");
    size_t min = 0;
    for (const Property& p : e.props) min += h.format == Format::ascii ? 1 : p.list ? p.count_size : p.size;
    if (static_cast<unsigned long long>(e.count) > remaining / min)
      throw IoError(path, "malformed PLY header, line " + std::to_string(e.line) + ": element '" + e.name + "' count " +
                              std::to_string(e.count) + " exceeds what the file can hold (truncated?)");
    remaining -= static_cast<size_t>(e.count) * min;
  }
  return h;
}

// Marks x, y, z of the vertex element and the corner list of the face element; checks both exist.
void assign_roles(Header& h, const std::string& path, Element*& ve, Element*& fe) {
  ve = fe = nullptr;
  for (Element& e : h.elements) {
    if (e.name == "vertex") ve = &e;
    if (e.name == "face") fe = &e;
  }
  if (!ve) throw IoError(path, "malformed PLY: no 'vertex' element");
  if (!fe) throw IoError(path, "malformed PLY: no 'face' element");
  for (int k = 0; k < 3; ++k) {
    const std::string name(1, "xyz"[k]);
    const auto it = std::find_if(ve->props.begin(), ve->props.end(), [&](const Property& p) { return p.name == name; });
    if (it == ve->props.end()) throw IoError(path, "malformed PLY: element 'vertex' has no '" + name + "' property");
    if (it->list) throw IoError(path, "malformed PLY: vertex property '" + name + "' is a list");
    it->role = k;
  }
  const auto it = std::find_if(fe->props.begin(), fe->props.end(), [](const Property& p) {
    return p.name == "vertex_indices" || p.name == "vertex_index";
  });
  if (it == fe->props.end()) throw IoError(path, "malformed PLY: element 'face' has no 'vertex_indices' property");
  if (!it->list || !is_integer(it->kind))
    throw IoError(path, "malformed PLY: face property '" + it->name + "' is not a list of integers");
  it->role = 3;
}

std::string truncated(const Element& e, long long i) {
  return "truncated: element " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count);
}

void read_ascii(std::string_view text, const Header& h, const Element* ve, const Element* fe, SoupBuilder& soup,
                const std::string& path) {
  LineCursor lines(text.substr(h.body), h.body_line);
  TextLine line;
  std::vector<std::string_view> t;
  for (const Element& e : h.elements) {
    for (long long i = 0; i < e.count; ++i) {
      do {
        if (!lines.next(line)) throw IoError(path, truncated(e, i));
        t = text::split_ws(line.text);
      } while (t.empty());
      const auto bad = [&](const std::string& what) {
        return IoError(path, at_line(line.number) + "element " + e.name + " " + std::to_string(i) + " " + what);
      };
      if (&e == fe) soup.begin_face(line.number);
      double p[3] = {0, 0, 0};
      size_t k = 0;
      for (const Property& pr : e.props) {
        if (k >= t.size()) throw bad("has too few values (" + std::to_string(t.size()) + ")");
        if (!pr.list) {
          if (pr.role >= 0 && !text::parse_double(t[k], p[pr.role]))
            throw bad("has an invalid " + pr.name + " value " + quoted(t[k]));
          ++k;
          continue;
        }
        long long n = 0;
        if (!text::parse_int(t[k], n) || n < 0) throw bad("has an invalid list count " + quoted(t[k]));
        ++k;
        if (static_cast<unsigned long long>(n) > t.size() - k)
          throw bad("has too few values (list '" + pr.name + "' of " + std::to_string(n) + ")");
        if (pr.role == 3) {
          for (long long j = 0; j < n; ++j) {
            long long v = 0;
            if (!text::parse_int(t[k + j], v)) throw bad("has an invalid vertex index " + quoted(t[k + j]));
            soup.add_corner(v);
          }
        }
        k += static_cast<size_t>(n);
      }
      if (k != t.size())
        throw bad("has too many values (" + std::to_string(t.size()) + ", expected " + std::to_string(k) + ")");
      if (&e == ve) soup.add_vertex(p, line.number);
    }
  }
  while (lines.next(line))
    if (!text::trim(line.text).empty())
      throw IoError(path, at_line(line.number) + "data after the last element (more items than the header declares)");
}

template <class T>
double decode(const unsigned char* b) {
  T v;
  std::memcpy(&v, b, sizeof v);
  return static_cast<double>(v);
}

// The scalar of type k at q (size bytes, byte-swapped when the file's order is not the host's).
double scalar_at(const char* q, Kind k, int size, bool swap) {
  unsigned char b[8];
  std::memcpy(b, q, size);
  if (swap) std::reverse(b, b + size);
  switch (k) {
    case Kind::i8: return decode<std::int8_t>(b);
    case Kind::u8: return decode<std::uint8_t>(b);
    case Kind::i16: return decode<std::int16_t>(b);
    case Kind::u16: return decode<std::uint16_t>(b);
    case Kind::i32: return decode<std::int32_t>(b);
    case Kind::u32: return decode<std::uint32_t>(b);
    case Kind::f32: return decode<float>(b);
    case Kind::f64: return decode<double>(b);
  }
  return 0;
}

void read_binary(std::string_view text, const Header& h, const Element* ve, const Element* fe, SoupBuilder& soup,
                 const std::string& path) {
  const bool little = h.format == Format::binary_le;
  const bool swap = little != (std::endian::native == std::endian::little);
  const char* data = text.data();
  size_t pos = h.body;
  const size_t end = text.size();
  for (const Element& e : h.elements) {
    for (long long i = 0; i < e.count; ++i) {
      if (&e == fe) soup.begin_face(0);
      double p[3] = {0, 0, 0};
      for (const Property& pr : e.props) {
        if (!pr.list) {
          if (end - pos < static_cast<size_t>(pr.size)) throw IoError(path, truncated(e, i));
          if (pr.role >= 0) p[pr.role] = scalar_at(data + pos, pr.kind, pr.size, swap);
          pos += pr.size;
          continue;
        }
        if (end - pos < static_cast<size_t>(pr.count_size)) throw IoError(path, truncated(e, i));
        const double c = scalar_at(data + pos, pr.count_kind, pr.count_size, swap);
        pos += pr.count_size;
        if (c < 0)
          throw IoError(path, "element " + e.name + " " + std::to_string(i) + " has a negative list count (" +
                                  std::to_string(static_cast<long long>(c)) + ")");
        const auto n = static_cast<size_t>(c);
        if (n > (end - pos) / pr.size) throw IoError(path, truncated(e, i));
        if (pr.role == 3)
          for (size_t j = 0; j < n; ++j)
            soup.add_corner(static_cast<long long>(scalar_at(data + pos + j * pr.size, pr.kind, pr.size, swap)));
        pos += n * pr.size;
      }
      if (&e == ve) soup.add_vertex(p, 0);
    }
  }
  // bytes after the last element are ignored (some writers pad)
}

}  // namespace
}  // namespace ply_impl

TriMesh read_ply(std::string_view bytes, const std::string& path) {
  using namespace ply_impl;
  const std::string_view text = skip_bom(bytes);
  Header h = parse_header(text, path);
  Element *ve = nullptr, *fe = nullptr;
  assign_roles(h, path, ve, fe);
  SoupBuilder soup(path);
  soup.reserve_vertices(static_cast<size_t>(ve->count));  // bounded by the file size in parse_header
  if (h.format == Format::ascii)
    read_ascii(text, h, ve, fe, soup, path);
  else
    read_binary(text, h, ve, fe, soup, path);
  return soup.finish();
}

}  // namespace atlas::mesh::io_detail

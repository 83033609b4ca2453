// ASCII OFF reader and writer (exact doubles, line-numbered errors).
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/text_parse.h"
#include "atlas/mesh/mesh_io.h"
#include "mesh_formats.h"

namespace atlas::mesh {
namespace {

// Splits text into logical lines with `#` comments and CR removed; keeps 1-based line numbers.
struct Line {
  int number;
  std::string_view text;
};

std::vector<Line> content_lines(std::string_view text) {
  std::vector<Line> out;
  int number = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    ++number;
    std::string_view line = text.substr(pos, end - pos);
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    line = text::trim(line);  // whitespace, including CR
    if (!line.empty()) out.push_back({number, line});
    if (end == text.size()) break;
    pos = end + 1;
  }
  return out;
}

using text::parse_double;
bool parse_long(std::string_view tok, long long& out) { return text::parse_int(tok, out); }
std::vector<std::string_view> tokens(std::string_view s) { return text::split_ws(s); }

std::string quote(std::string_view s) { return text::quoted(s); }

}  // namespace

TriMesh parse_off(const std::string& text, const std::string& name) {
  if (text.empty()) throw IoError(name, "empty file");
  if (text.find('\0') != std::string::npos)
    throw IoError(name, "not an ASCII OFF file (binary data: NUL bytes found)");
  const std::vector<Line> lines = content_lines(io_detail::skip_bom(text));  // a UTF-8 BOM is skipped
  if (lines.empty()) throw IoError(name, "empty file (only comments or blank lines)");

  size_t li = 0;
  std::vector<std::string_view> head = tokens(lines[0].text);
  const std::string_view kw = head[0];
  std::string_view base = kw;
  // Accept OFF and its per-vertex-attribute variants (COFF, NOFF, CNOFF, STOFF ...), 3-D only.
  if (base.size() < 3 || base.substr(base.size() - 3) != "OFF")
    throw IoError(name, "not an OFF file (line " + std::to_string(lines[0].number) + " starts with " +
                            quote(kw) + ", expected 'OFF')");
  if (base.find('4') != std::string_view::npos || base.find('n') != std::string_view::npos)
    throw IoError(name, "unsupported OFF variant " + quote(kw) + " (only 3-D OFF is supported)");
  head.erase(head.begin());
  if (!head.empty() && head[0] == "BINARY") throw IoError(name, "binary OFF is not supported");
  ++li;
  if (head.empty()) {
    if (li >= lines.size()) throw IoError(name, "truncated: no vertex/face counts after the OFF line");
    head = tokens(lines[li].text);
    ++li;
  }
  const int count_line = lines[li - 1].number;
  if (head.size() < 2)
    throw IoError(name, "line " + std::to_string(count_line) + ": expected 'nv nf [ne]' counts");
  long long nv = 0, nf = 0;
  if (!parse_long(head[0], nv) || !parse_long(head[1], nf) || nv < 0 || nf < 0)
    throw IoError(name, "line " + std::to_string(count_line) + ": invalid vertex/face counts " +
                            quote(lines[li - 1].text));
  constexpr long long kMaxCount = 200'000'000;
  if (nv > kMaxCount || nf > kMaxCount)
    throw IoError(name, "line " + std::to_string(count_line) + ": implausible counts (" +
                            std::to_string(nv) + " vertices, " + std::to_string(nf) + " faces)");
  if (li + static_cast<size_t>(nv) > lines.size())
    throw IoError(name, "truncated: header declares " + std::to_string(nv) + " vertices, file has " +
                            std::to_string(lines.size() - li) + " data lines");

  TriMesh m;
  m.V.resize(nv, 3);
  for (long long v = 0; v < nv; ++v, ++li) {
    const auto t = tokens(lines[li].text);
    if (t.size() < 3)
      throw IoError(name, "line " + std::to_string(lines[li].number) + ": vertex " + std::to_string(v) +
                              " needs 3 coordinates, found " + std::to_string(t.size()));
    double p[3];
    for (int k = 0; k < 3; ++k) {
      if (!parse_double(t[k], p[k]))
        throw IoError(name, "line " + std::to_string(lines[li].number) + ": vertex " + std::to_string(v) +
                                " has an invalid coordinate " + quote(t[k]));
      m.V(v, k) = p[k];
    }
    // NaN/Inf are left to the validator (it counts them); finite values beyond 1e30 overflow later
    if (!io_detail::point_ok(p, true))
      io_detail::throw_bad_point(name, p, lines[li].number, "vertex " + std::to_string(v), true);
  }

  std::vector<std::array<int, 3>> tris;
  tris.reserve(std::min(static_cast<size_t>(nf), lines.size() - li));  // one line per face: bounded by the file
  for (long long f = 0; f < nf; ++f, ++li) {
    if (li >= lines.size())
      throw IoError(name, "truncated: header declares " + std::to_string(nf) + " faces, file ends after " +
                              std::to_string(f));
    const auto t = tokens(lines[li].text);
    long long n = 0;
    if (t.empty() || !parse_long(t[0], n))
      throw IoError(name, "line " + std::to_string(lines[li].number) + ": face " + std::to_string(f) +
                              " does not start with a vertex count");
    if (n < 3)
      throw IoError(name, "line " + std::to_string(lines[li].number) + ": face " + std::to_string(f) +
                              " has " + std::to_string(n) + " vertices (at least 3 needed)");
    if (static_cast<long long>(t.size()) < n + 1)
      throw IoError(name, "line " + std::to_string(lines[li].number) + ": face " + std::to_string(f) +
                              " declares " + std::to_string(n) + " vertices but lists " +
                              std::to_string(t.size() - 1));
    std::vector<int> idx(n);
    for (long long k = 0; k < n; ++k) {
      long long x;
      if (!parse_long(t[k + 1], x))
        throw IoError(name, "line " + std::to_string(lines[li].number) + ": face " + std::to_string(f) +
                                " has an invalid vertex index " + quote(t[k + 1]));
      if (x < 0 || x >= nv)
        throw IoError(name, "line " + std::to_string(lines[li].number) + ": face " + std::to_string(f) +
                                " refers to vertex " + std::to_string(x) + ", out of range (the file has " +
                                std::to_string(nv) + " vertices)");
      idx[k] = static_cast<int>(x);
    }
    for (long long k = 1; k + 1 < n; ++k) tris.push_back({idx[0], idx[k], idx[k + 1]});
  }
  m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) m.F(f, k) = tris[f][k];
  return m;
}

std::string format_off(const TriMesh& m) {
  std::string s;
  s.reserve(static_cast<size_t>(m.V.rows()) * 72 + static_cast<size_t>(m.F.rows()) * 24 + 64);
  s += "OFF\n" + std::to_string(m.V.rows()) + " " + std::to_string(m.F.rows()) + " 0\n";
  char buf[128];
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", m.V(v, 0), m.V(v, 1), m.V(v, 2));
    s += buf;
  }
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    std::snprintf(buf, sizeof buf, "3 %d %d %d\n", m.F(f, 0), m.F(f, 1), m.F(f, 2));
    s += buf;
  }
  return s;
}

}  // namespace atlas::mesh

#include "atlas/landmarks/landmark_set.h"

#include <cctype>
#include <charconv>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/text_parse.h"

namespace atlas::landmarks {
namespace {

std::string trim(const std::string& s) { return std::string(text::trim(s)); }

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  for (auto t : text::split_ws(s)) out.emplace_back(t);
  return out;
}

bool to_double(const std::string& tok, double& x) { return text::parse_double(tok, x); }
bool to_index(const std::string& tok, long long& x) { return text::parse_int(tok, x); }

}  // namespace

std::vector<int> LandmarkSet::vertices() const {
  std::vector<int> v;
  for (const auto& l : items) v.push_back(l.vertex);
  return v;
}

std::vector<std::string> LandmarkSet::names() const {
  std::vector<std::string> v;
  for (const auto& l : items) v.push_back(l.name);
  return v;
}

LandmarkText parse_landmarks(const std::string& text, const std::string& source) {
  if (text.find('\0') != std::string::npos) throw IoError(source, "not a landmark text file (binary data)");
  LandmarkText out;
  size_t pos = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // a UTF-8 byte-order mark
  int number = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++number;
    std::string name;
    if (const size_t h = line.find('#'); h != std::string::npos) {
      name = trim(line.substr(h + 1));
      line = line.substr(0, h);
    }
    const auto tok = split_ws(line);
    if (tok.empty()) continue;
    const std::string where = "line " + std::to_string(number) + ": ";
    if (tok[0] == "pair") {
      if (tok.size() != 3) throw IoError(source, where + "expected 'pair NAME_A NAME_B' (two landmark names)");
      out.pairs.push_back({number, tok[1], tok[2]});
      continue;
    }
    LandmarkEntry e;
    e.line = number;
    e.name = name;
    if (tok.size() == 1) {
      long long idx;
      if (!to_index(tok[0], idx)) throw IoError(source, where + text::quoted(tok[0]) + " is not a vertex index");
      e.index = idx;
    } else if (tok.size() == 3) {
      Vec3 p;
      for (int k = 0; k < 3; ++k)
        if (!to_double(tok[k], p[k])) throw IoError(source, where + text::quoted(tok[k]) + " is not a number");
      if (!p.allFinite()) throw IoError(source, where + "non-finite landmark coordinate");
      e.point = p;
    } else {
      throw IoError(source, where + "expected a vertex index or 'x y z', found " + std::to_string(tok.size()) +
                                " values");
    }
    out.entries.push_back(std::move(e));
  }
  return out;
}

LandmarkSet resolve_landmarks(const LandmarkText& text, const mesh::TriMesh& mesh, const std::string& source,
                              int min_count) {
  const std::vector<LandmarkEntry>& entries = text.entries;
  LandmarkSet set;
  set.source = source;
  const long long nv = mesh.V.rows();
  if (static_cast<int>(entries.size()) < min_count)
    throw IoError(source, std::to_string(entries.size()) + " landmarks given, at least " + std::to_string(min_count) +
                              " needed");
  std::unordered_map<int, int> first_line;
  std::unordered_map<std::string, int> name_line;
  // a point landmark must lie on (or near) the surface: within the longest edge (a point inside a
  // face is at most that far from a vertex) plus 5% of the bounding-box diagonal (rounding, a
  // point picked on a finer version of the mesh)
  double snap_limit = -1;
  auto limit = [&] {
    if (snap_limit >= 0) return snap_limit;
    double edge = 0;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int i = mesh.F(f, k), j = mesh.F(f, (k + 1) % 3);
        if (i >= 0 && j >= 0 && i < nv && j < nv) edge = std::max(edge, (mesh.V.row(i) - mesh.V.row(j)).norm());
      }
    const double diag = nv ? (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm() : 0.0;
    snap_limit = edge + kSnapDiagonalFraction * diag;
    return snap_limit;
  };
  for (const auto& e : entries) {
    const std::string where = "line " + std::to_string(e.line) + ": ";
    Landmark l;
    l.name = e.name;
    if (e.index) {
      if (*e.index < 0 || *e.index >= nv)
        throw IoError(source, where + "landmark index " + std::to_string(*e.index) + " out of range (the mesh has " +
                                  std::to_string(nv) + " vertices)");
      l.vertex = static_cast<int>(*e.index);
    } else {
      if (nv == 0) throw IoError(source, where + "cannot snap a point to a mesh without vertices");
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index v = 0; v < nv; ++v) {
        const double d = (mesh.V.row(v).transpose() - *e.point).squaredNorm();
        if (d < best) {
          best = d;
          l.vertex = static_cast<int>(v);
        }
      }
      if (l.vertex < 0) throw IoError(source, where + "no finite vertex to snap to");
      l.snap_distance = std::sqrt(best);
      l.snapped = true;
      if (!(l.snap_distance <= limit())) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "the point is %.4g from the nearest vertex, more than %.4g (the longest edge + 5%% of the mesh's size): not on this mesh",
                      l.snap_distance, limit());
        throw IoError(source, where + buf);
      }
    }
    l.position = mesh.V.row(l.vertex).transpose();
    if (auto [it, inserted] = first_line.emplace(l.vertex, e.line); !inserted)
      throw IoError(source, where + "landmark vertex " + std::to_string(l.vertex) + " is already used on line " +
                                std::to_string(it->second) + " (landmarks must be distinct vertices)");
    if (!l.name.empty())
      if (auto [it, inserted] = name_line.emplace(l.name, e.line); !inserted)
        throw IoError(source, where + "landmark name '" + l.name + "' is already used on line " + std::to_string(it->second) +
                                  " (names must be distinct)");
    set.items.push_back(l);
  }
  // mirror pairs, by name
  std::vector<int> in_pair(set.items.size(), 0);
  for (const PairEntry& p : text.pairs) {
    const std::string where = "line " + std::to_string(p.line) + ": ";
    auto find = [&](const std::string& name) {
      for (size_t k = 0; k < set.items.size(); ++k)
        if (set.items[k].name == name) return static_cast<int>(k);  // names are distinct (checked above)
      throw IoError(source, where + "pair names '" + name + "', which is not a landmark name");
    };
    const int a = find(p.a), b = find(p.b);
    if (a == b) throw IoError(source, where + "a landmark cannot be its own mirror pair");
    for (int k : {a, b})
      if (in_pair[k]++) throw IoError(source, where + "landmark '" + set.items[k].name + "' is already in a pair");
    set.mirror_pairs.emplace_back(a, b);
  }
  return set;
}

LandmarkSet read_landmarks(const std::string& path, const mesh::TriMesh& mesh, int min_count) {
  return resolve_landmarks(parse_landmarks(read_file(path), path), mesh, path, min_count);
}

void write_landmarks(const std::string& path, const LandmarkSet& set) {
  std::string s = "# ShapeAtlas landmarks: one vertex index (0-based) per line, name after '#'\n";
  for (const auto& l : set.items) s += std::to_string(l.vertex) + (l.name.empty() ? "" : "  # " + l.name) + "\n";
  for (auto [a, b] : set.mirror_pairs) {
    if (set.items[a].name.empty() || set.items[b].name.empty())
      throw IoError(path, "cannot write a mirror pair of unnamed landmarks (pairs are written by name)");
    s += "pair " + set.items[a].name + " " + set.items[b].name + "\n";
  }
  write_file_atomic(path, s);
}

void check_collection(const std::vector<LandmarkSet>& sets) {
  if (sets.empty()) return;
  const LandmarkSet& ref = sets.front();
  for (size_t i = 1; i < sets.size(); ++i) {
    const LandmarkSet& s = sets[i];
    if (s.size() != ref.size())
      throw InvalidArgument(s.source + ": " + std::to_string(s.size()) + " landmarks, but " + ref.source + " has " +
                            std::to_string(ref.size()) + " (a collection needs the same landmarks on every shape)");
    for (int k = 0; k < s.size(); ++k)
      if (s.items[k].name != ref.items[k].name)
        throw InvalidArgument(s.source + ": landmark " + std::to_string(k + 1) + " is named '" + s.items[k].name +
                              "', but in " + ref.source + " it is '" + ref.items[k].name + "'");
    if (s.mirror_pairs != ref.mirror_pairs)
      throw InvalidArgument(s.source + ": its left/right pairs differ from those of " + ref.source +
                            " (a collection needs the same pairs on every shape)");
  }
}

}  // namespace atlas::landmarks

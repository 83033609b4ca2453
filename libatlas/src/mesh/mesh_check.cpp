#include "atlas/mesh/mesh_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <queue>
#include <unordered_map>

#include "atlas/core/error.h"
#include "atlas/mesh/mesh_repair.h"
#include "detail_topology.h"

namespace atlas::mesh {
namespace detail {

EdgeTable build_edge_table(const Faces& F, int n) {
  EdgeTable et;
  et.half.reserve(static_cast<size_t>(F.rows()) * 3);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a == b) continue;  // degenerate corner: no edge
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      et.half.push_back({lo * static_cast<std::uint64_t>(n) + hi, f, a, b});
    }
  std::sort(et.half.begin(), et.half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  for (size_t i = 0; i < et.half.size(); ++i)
    if (i == 0 || et.half[i].key != et.half[i - 1].key) et.group.push_back(static_cast<int>(i));
  et.group.push_back(static_cast<int>(et.half.size()));
  if (et.half.empty()) et.group = {0};
  return et;
}

bool consistent_orientation(const Faces& F, const EdgeTable& et, std::vector<char>& flip) {
  const int nf = static_cast<int>(F.rows());
  // adjacency through two-face edges: (neighbour, same_direction)
  std::vector<std::vector<std::pair<int, bool>>> adj(nf);
  for (int g = 0; g < et.num_edges(); ++g) {
    const int b = et.group[g], e = et.group[g + 1];
    if (e - b != 2) continue;
    const HalfEdge& h0 = et.half[b];
    const HalfEdge& h1 = et.half[b + 1];
    if (h0.face == h1.face) continue;
    const bool same = (h0.from == h1.from);
    adj[h0.face].push_back({h1.face, same});
    adj[h1.face].push_back({h0.face, same});
  }
  flip.assign(nf, 0);
  std::vector<char> seen(nf, 0);
  bool ok = true;
  std::queue<int> q;
  for (int s = 0; s < nf; ++s) {
    if (seen[s]) continue;
    seen[s] = 1;
    q.push(s);
    while (!q.empty()) {
      const int f = q.front();
      q.pop();
      for (auto [g, same] : adj[f]) {
        const char want = same ? !flip[f] : flip[f];
        if (!seen[g]) {
          seen[g] = 1;
          flip[g] = want;
          q.push(g);
        } else if (flip[g] != want) {
          ok = false;
        }
      }
    }
  }
  return ok;
}

std::vector<std::vector<int>> boundary_loops(const EdgeTable& et) {
  // outgoing boundary half-edges per vertex
  std::unordered_multimap<int, int> out;
  std::vector<const HalfEdge*> bnd;
  for (int g = 0; g < et.num_edges(); ++g)
    if (et.group[g + 1] - et.group[g] == 1) bnd.push_back(&et.half[et.group[g]]);
  for (size_t i = 0; i < bnd.size(); ++i) out.emplace(bnd[i]->from, static_cast<int>(i));
  std::vector<char> used(bnd.size(), 0);
  std::vector<std::vector<int>> loops;
  for (size_t s = 0; s < bnd.size(); ++s) {
    if (used[s]) continue;
    std::vector<int> loop;
    int cur = static_cast<int>(s);
    while (cur >= 0 && !used[cur]) {
      used[cur] = 1;
      loop.push_back(bnd[cur]->from);
      const int next_v = bnd[cur]->to;
      int next = -1;
      auto range = out.equal_range(next_v);
      for (auto it = range.first; it != range.second; ++it)
        if (!used[it->second]) {
          next = it->second;
          break;
        }
      cur = next;
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

}  // namespace detail

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::Usable: return "usable";
    case Verdict::Repairable: return "usable after safe repair";
    default: return "not usable";
  }
}

bool MeshReport::closed_genus0() const {
  return faces > 0 && components == 1 && boundary_edges == 0 && nonmanifold_edges == 0 &&
         nonmanifold_vertices == 0 && orientable && genus == 0;
}

namespace {

struct Key3 {
  std::uint64_t a, b, c;
  bool operator==(const Key3& o) const { return a == o.a && b == o.b && c == o.c; }
};
struct Key3Hash {
  size_t operator()(const Key3& k) const { return k.a * 0x9E3779B97F4A7C15ull ^ (k.b + 0x632BE59BD9B4E019ull) * 31 ^ k.c; }
};
std::uint64_t bits(double x) {
  if (x == 0.0) x = 0.0;  // -0 and +0 are the same position
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

// Topology and geometry counts, without the verdict.
MeshReport measure(const TriMesh& m, const CheckOptions& opts) {
  MeshReport r;
  const int nv = static_cast<int>(m.V.rows()), nf = static_cast<int>(m.F.rows());
  r.vertices = nv;
  r.faces = nf;
  if (nf > 0 && (m.F.minCoeff() < 0 || m.F.maxCoeff() >= nv))
    throw InvalidArgument("check_mesh: a face index is outside [0, #V)");

  for (int v = 0; v < nv; ++v)
    if (!m.V.row(v).allFinite()) {
      if (r.first_nonfinite_vertex < 0) r.first_nonfinite_vertex = v;
      ++r.nonfinite_vertices;
    }

  std::vector<char> referenced(nv, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) referenced[m.F(f, k)] = 1;
  for (int v = 0; v < nv; ++v) r.referenced_vertices += referenced[v];
  r.unreferenced_vertices = nv - r.referenced_vertices;

  {
    std::unordered_map<Key3, int, Key3Hash> seen;
    seen.reserve(nv * 2);
    for (int v = 0; v < nv; ++v) {
      if (!m.V.row(v).allFinite()) continue;
      auto [it, inserted] = seen.emplace(Key3{bits(m.V(v, 0)), bits(m.V(v, 1)), bits(m.V(v, 2))}, v);
      if (!inserted) ++r.duplicate_vertices;
    }
  }

  const double diag = [&] {
    double d = 0;
    if (nv > 0 && r.nonfinite_vertices == 0) d = bbox_diagonal(m);
    return d;
  }();
  const double area_tol = opts.rel_degenerate_area * diag * diag;
  for (int f = 0; f < nf; ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    bool degenerate = (a == b || b == c || a == c);
    if (!degenerate) {
      const Vec3 p0 = m.V.row(a), p1 = m.V.row(b), p2 = m.V.row(c);
      const double area = 0.5 * (p1 - p0).cross(p2 - p0).norm();
      degenerate = std::isfinite(area) && area <= area_tol;
    }
    if (degenerate) {
      if (r.first_degenerate_face < 0) r.first_degenerate_face = f;
      ++r.degenerate_faces;
    }
  }

  const detail::EdgeTable et = detail::build_edge_table(m.F, nv);
  r.edges = et.num_edges();
  detail::UnionFind corners(3 * nf);
  auto corner_of = [&](int f, int v) {
    for (int k = 0; k < 3; ++k)
      if (m.F(f, k) == v) return 3 * f + k;
    return 3 * f;
  };
  for (int g = 0; g < et.num_edges(); ++g) {
    const int b = et.group[g], e = et.group[g + 1];
    const int count = e - b;
    if (count == 1) ++r.boundary_edges;
    if (count > 2) {
      ++r.nonmanifold_edges;
      if (r.first_nonmanifold_edge_face < 0) r.first_nonmanifold_edge_face = et.half[b].face;
    }
    if (count == 2 && et.half[b].from == et.half[b + 1].from) ++r.inconsistent_edges;
    for (int i = b + 1; i < e; ++i) {
      const int f0 = et.half[b].face, fi = et.half[i].face;
      corners.unite(corner_of(f0, et.half[b].from), corner_of(fi, et.half[b].from));
      corners.unite(corner_of(f0, et.half[b].to), corner_of(fi, et.half[b].to));
    }
  }
  {
    std::vector<int> fan_root(nv, -1);
    std::vector<char> bad(nv, 0);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const int v = m.F(f, k);
        if (m.F(f, (k + 1) % 3) == v || m.F(f, (k + 2) % 3) == v) continue;
        const int root = corners.find(3 * f + k);
        if (fan_root[v] < 0) fan_root[v] = root;
        else if (fan_root[v] != root) bad[v] = 1;
      }
    for (int v = 0; v < nv; ++v) r.nonmanifold_vertices += bad[v];
  }

  detail::UnionFind comp(nv);
  for (int f = 0; f < nf; ++f) {
    comp.unite(m.F(f, 0), m.F(f, 1));
    comp.unite(m.F(f, 0), m.F(f, 2));
  }
  for (int v = 0; v < nv; ++v)
    if (referenced[v] && comp.find(v) == v) ++r.components;

  const auto loops = detail::boundary_loops(et);
  r.boundary_loops = static_cast<int>(loops.size());
  for (const auto& l : loops) r.boundary_loop_sizes.push_back(static_cast<int>(l.size()));
  std::sort(r.boundary_loop_sizes.rbegin(), r.boundary_loop_sizes.rend());

  std::vector<char> flip;
  r.orientable = detail::consistent_orientation(m.F, et, flip);
  r.euler = r.referenced_vertices - r.edges + nf;
  if (r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0 && r.orientable) {
    const int twice = 2 * r.components - r.euler - r.boundary_loops;
    r.genus = twice >= 0 && twice % 2 == 0 ? twice / 2 : -1;
  }
  if (r.nonfinite_vertices == 0) r.signed_volume = signed_volume(m);
  return r;
}

// Reason the mesh cannot be used even after safe repairs ("" when there is none).
std::string hard_reason(const MeshReport& r, const CheckOptions& opts) {
  if (r.faces == 0) return "no faces";
  if (r.nonfinite_vertices > 0)
    return detail::plural(r.nonfinite_vertices, "vertex") + " with non-finite (NaN/Inf) coordinates (first: vertex " +
           std::to_string(r.first_nonfinite_vertex) + ")";
  if (r.degenerate_faces > 0)
    return detail::plural(r.degenerate_faces, "degenerate (zero-area) face") + " (first: face " +
           std::to_string(r.first_degenerate_face) + ")";
  if (r.nonmanifold_edges > 0)
    return detail::plural(r.nonmanifold_edges, "non-manifold edge") + " (shared by more than two faces; first at face " +
           std::to_string(r.first_nonmanifold_edge_face) + ")";
  if (!r.orientable) return "not orientable (no consistent face orientation exists)";
  for (int s : r.boundary_loop_sizes)
    if (s > opts.max_hole_edges)
      return "open surface: boundary loop of " + std::to_string(s) + " edges (larger than the hole-closing limit of " +
             std::to_string(opts.max_hole_edges) + ")";
  return "";
}

std::string topology_reason(const MeshReport& r) {
  if (r.components > 1) return detail::plural(r.components, "connected component") + " (one closed surface needed)";
  if (r.nonmanifold_vertices > 0) return detail::plural(r.nonmanifold_vertices, "non-manifold vertex") + " (pinched surface)";
  if (r.boundary_edges > 0) return "open surface: " + detail::plural(r.boundary_loops, "boundary loop");
  if (r.genus != 0)
    return r.genus > 0 ? "genus " + std::to_string(r.genus) + " (genus 0 needed)" : "topology undefined";
  return "";
}

}  // namespace

MeshReport check_mesh(const TriMesh& m, const CheckOptions& opts) {
  MeshReport r = measure(m, opts);
  // Coincident vertices of a closed manifold are distinct points of the topology (the surface
  // touches itself): usable as they are, and never merged (that would pinch the surface).
  const bool clean = r.closed_genus0() && r.inconsistent_edges == 0 && r.unreferenced_vertices == 0 && r.degenerate_faces == 0 &&
                     r.nonfinite_vertices == 0 && r.signed_volume > 0;
  if (clean) {
    r.verdict = Verdict::Usable;
    r.reason = "closed genus-0 surface";
    return r;
  }
  if (std::string hard = hard_reason(r, opts); !hard.empty()) {
    r.verdict = Verdict::NotUsable;
    r.reason = hard;
    return r;
  }
  // Try the safe repairs and judge the outcome.
  RepairOptions ro;
  ro.max_hole_edges = opts.max_hole_edges;
  const RepairResult rep = repair_mesh(m, ro);
  const MeshReport after = measure(rep.mesh, opts);
  const bool fixed = after.closed_genus0() && after.inconsistent_edges == 0 && after.unreferenced_vertices == 0 && after.degenerate_faces == 0 &&
                     after.signed_volume > 0;
  if (fixed) {
    r.verdict = Verdict::Repairable;
    r.repairs = rep.actions;
    std::string s = "needs repair: ";
    for (size_t i = 0; i < r.repairs.size(); ++i) s += (i ? "; " : "") + r.repairs[i];
    r.reason = s;
    return r;
  }
  r.verdict = Verdict::NotUsable;
  std::string why = topology_reason(after);
  if (why.empty()) why = hard_reason(after, opts);
  if (why.empty() && after.degenerate_faces > 0)
    why = std::to_string(after.degenerate_faces) + " degenerate (zero-area) faces remain after the safe repair";
  if (why.empty() && !(after.signed_volume > 0)) {
    char v[64];
    std::snprintf(v, sizeof v, "%.3g", after.signed_volume);
    why = std::string("it encloses no volume after the safe repair (signed volume ") + v +
          "): a flat or collapsed surface, or one whose faces all point inwards";
  }
  if (why.empty()) why = "not a clean closed genus-0 surface after repair";
  r.reason = why;
  return r;
}

std::string summary_line(const MeshReport& r) {
  std::string s = "V=" + std::to_string(r.vertices) + " F=" + std::to_string(r.faces) + " E=" + std::to_string(r.edges) +
                  " chi=" + std::to_string(r.euler) + " genus=" + (r.genus >= 0 ? std::to_string(r.genus) : "?") +
                  " components=" + std::to_string(r.components) + " boundary=" + std::to_string(r.boundary_edges) + "/" +
                  std::to_string(r.boundary_loops);
  return s;
}

}  // namespace atlas::mesh

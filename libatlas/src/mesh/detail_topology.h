#pragma once
// Private helpers shared by mesh_check.cpp and mesh_repair.cpp.
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "atlas/mesh/tri_mesh.h"

namespace atlas::mesh::detail {

/// "3 faces", "1 face": a count with its noun in messages.
inline std::string plural(int n, const std::string& what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); }

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// One directed face edge (from -> to) of face `face`.
struct HalfEdge {
  std::uint64_t key;  // undirected key: min * n + max
  int face;
  int from, to;
};

// All face edges grouped by undirected edge: edges in [group[g], group[g+1]).
struct EdgeTable {
  std::vector<HalfEdge> half;
  std::vector<int> group;  // start offsets, size = #edges + 1
  int num_edges() const { return static_cast<int>(group.size()) - 1; }
};

EdgeTable build_edge_table(const Faces& F, int num_vertices);

// Orientation flips making all two-face edges consistent; returns false if impossible.
// flip[f] = 1 when face f must be reversed. Non-manifold and boundary edges impose nothing.
bool consistent_orientation(const Faces& F, const EdgeTable& et, std::vector<char>& flip);

// Boundary loops (edges used by one face) as vertex cycles following face orientation.
std::vector<std::vector<int>> boundary_loops(const EdgeTable& et);

}  // namespace atlas::mesh::detail

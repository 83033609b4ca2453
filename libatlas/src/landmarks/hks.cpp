// Heat kernel signature and its maxima (see hks.h).
#include "atlas/landmarks/hks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/landmarks/mobius_voting.h"

namespace atlas::landmarks {
namespace {

// vertex adjacency with edge lengths (CSR)
struct Adjacency {
  std::vector<int> start, to;
  std::vector<double> len;
  explicit Adjacency(const mesh::TriMesh& m) {
    const int nv = static_cast<int>(m.V.rows());
    std::vector<std::pair<int, int>> e;
    e.reserve(static_cast<size_t>(m.F.rows()) * 6);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
        e.emplace_back(a, b);
        e.emplace_back(b, a);
      }
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
    start.assign(static_cast<size_t>(nv) + 1, 0);
    for (const auto& [a, b] : e) ++start[static_cast<size_t>(a) + 1];
    for (int v = 0; v < nv; ++v) start[static_cast<size_t>(v) + 1] += start[static_cast<size_t>(v)];
    to.resize(e.size());
    len.resize(e.size());
    for (size_t i = 0; i < e.size(); ++i) {
      to[i] = e[i].second;
      len[i] = (m.V.row(e[i].first) - m.V.row(e[i].second)).norm();
    }
  }
};

// Dijkstra from `source` within `limit`; `visit(v, d)` is called as each vertex is settled and
// returns false to stop early. `dist` must be +inf everywhere on entry; the touched entries are
// reset before returning.
template <class Visit>
void bounded_dijkstra(const Adjacency& g, int source, double limit, std::vector<double>& dist, Visit visit) {
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  std::vector<int> touched{source};
  dist[static_cast<size_t>(source)] = 0;
  heap.emplace(0.0, source);
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[static_cast<size_t>(v)]) continue;
    if (!visit(v, d)) break;
    for (int i = g.start[static_cast<size_t>(v)]; i < g.start[static_cast<size_t>(v) + 1]; ++i) {
      const int w = g.to[static_cast<size_t>(i)];
      const double nd = d + g.len[static_cast<size_t>(i)];
      if (nd <= limit && nd < dist[static_cast<size_t>(w)]) {
        if (!std::isfinite(dist[static_cast<size_t>(w)])) touched.push_back(w);
        dist[static_cast<size_t>(w)] = nd;
        heap.emplace(nd, w);
      }
    }
  }
  for (int v : touched) dist[static_cast<size_t>(v)] = std::numeric_limits<double>::infinity();
}

}  // namespace

Eigen::VectorXd heat_kernel_signature(const mesh::LaplaceSpectrum& s, double t) {
  ATLAS_REQUIRE(t > 0 && std::isfinite(t), "heat_kernel_signature: the time must be positive");
  ATLAS_REQUIRE(s.values.size() > 0 && s.vectors.cols() == s.values.size(), "heat_kernel_signature: empty spectrum");
  const Eigen::ArrayXd w = (-s.values.array().max(0.0) * t).exp();  // the 0 eigenvalue can come out -1e-15
  return (s.vectors.array().square().rowwise() * w.transpose()).rowwise().sum().matrix();
}

Eigen::VectorXd edge_distances(const mesh::TriMesh& mesh, int source, double limit) {
  ATLAS_REQUIRE(source >= 0 && source < mesh.V.rows(), "edge_distances: vertex " + std::to_string(source) + " out of range");
  const Adjacency g(mesh);
  std::vector<double> dist(static_cast<size_t>(mesh.V.rows()), std::numeric_limits<double>::infinity());
  Eigen::VectorXd out = Eigen::VectorXd::Constant(mesh.V.rows(), std::numeric_limits<double>::infinity());
  bounded_dijkstra(g, source, limit, dist, [&](int v, double d) {
    out[v] = d;
    return true;
  });
  return out;
}

DetectedLandmarks detect_landmarks(const mesh::TriMesh& mesh, const DetectOptions& o) {
  ATLAS_REQUIRE(o.eigenpairs >= 2, "detect_landmarks: at least 2 eigenpairs");
  ATLAS_REQUIRE(o.time > 0 && std::isfinite(o.time), "detect_landmarks: the HKS time must be positive");
  ATLAS_REQUIRE(o.radius > 0 && std::isfinite(o.radius), "detect_landmarks: the radius must be positive");
  ATLAS_REQUIRE(o.count >= 0, "detect_landmarks: count must be >= 0");
  DetectedLandmarks out;
  const int nv = static_cast<int>(mesh.V.rows());
  out.spectrum = mesh::laplace_spectrum(mesh, std::min(o.eigenpairs, nv - 1));
  if (!out.spectrum.converged) throw NumericalError("detect_landmarks: the Laplace eigen-solver " + out.spectrum.status);
  out.signature = heat_kernel_signature(out.spectrum, o.time);
  out.truncation = std::exp(-std::max(0.0, out.spectrum.values[out.spectrum.values.size() - 1]) * o.time);
  const Eigen::VectorXd& h = out.signature;
  const Adjacency g(mesh);
  // candidates: 1-ring maxima (ties broken by index, so a flat top gives one maximum)
  auto higher = [&](int a, int b) { return h[a] > h[b] || (h[a] == h[b] && a < b); };
  std::vector<int> cand;
  for (int v = 0; v < nv; ++v) {
    bool top = g.start[static_cast<size_t>(v)] < g.start[static_cast<size_t>(v) + 1];
    for (int i = g.start[static_cast<size_t>(v)]; top && i < g.start[static_cast<size_t>(v) + 1]; ++i)
      top = higher(v, g.to[static_cast<size_t>(i)]);
    if (top) cand.push_back(v);
  }
  // maxima over the geodesic disc of radius r
  const double r = o.radius * std::sqrt(out.spectrum.area);
  std::vector<double> dist(static_cast<size_t>(nv), std::numeric_limits<double>::infinity());
  std::vector<int> maxima;
  for (int v : cand) {
    bool top = true;
    bounded_dijkstra(g, v, r, dist, [&](int w, double) { return top = (w == v || higher(v, w)); });
    if (top) maxima.push_back(v);
  }
  std::sort(maxima.begin(), maxima.end(), higher);
  const double mean = h.mean();
  const double floor = maxima.empty() ? 0 : mean + o.min_relative * (h[maxima.front()] - mean);
  for (int v : maxima) {
    if (h[v] < floor) break;
    if (o.count > 0 && static_cast<int>(out.vertices.size()) >= o.count) break;
    out.vertices.push_back(v);
    out.hks.push_back(h[v]);
  }
  return out;
}

Eigen::MatrixXd edge_distance_matrix(const mesh::TriMesh& mesh, const std::vector<int>& vs) {
  const int nv = static_cast<int>(mesh.V.rows());
  for (int v : vs) ATLAS_REQUIRE(v >= 0 && v < nv, "edge_distance_matrix: vertex " + std::to_string(v) + " out of range");
  const Adjacency g(mesh);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<size_t>(nv), inf);
  std::vector<int> slot(static_cast<size_t>(nv), -1);
  for (size_t i = 0; i < vs.size(); ++i) slot[static_cast<size_t>(vs[i])] = static_cast<int>(i);
  const auto n = static_cast<Eigen::Index>(vs.size());
  Eigen::MatrixXd D = Eigen::MatrixXd::Constant(n, n, inf);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index found = 0;
    bounded_dijkstra(g, vs[static_cast<size_t>(i)], inf, dist, [&](int v, double d) {
      if (slot[static_cast<size_t>(v)] >= 0) {
        for (Eigen::Index j = 0; j < n; ++j)  // repeated vertices share a slot
          if (vs[static_cast<size_t>(j)] == v) D(i, j) = d, ++found;
      }
      return found < n;
    });
  }
  return D;
}

std::vector<int> farthest_points(const mesh::TriMesh& mesh, int count, const std::vector<int>& seeds) {
  const int nv = static_cast<int>(mesh.V.rows());
  ATLAS_REQUIRE(nv > 0 && count >= 0, "farthest_points: empty mesh or negative count");
  for (int s : seeds) ATLAS_REQUIRE(s >= 0 && s < nv, "farthest_points: seed vertex out of range");
  const Adjacency g(mesh);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<size_t>(nv), inf), scratch(static_cast<size_t>(nv), inf);
  std::vector<int> out = seeds.empty() ? std::vector<int>{0} : seeds;
  auto add = [&](int s) {  // dist = min(dist, distance from s); a search stops where dist is already smaller
    bounded_dijkstra(g, s, inf, scratch, [&](int v, double d) {
      dist[static_cast<size_t>(v)] = std::min(dist[static_cast<size_t>(v)], d);
      return true;
    });
  };
  for (int s : out) add(s);
  const size_t want = static_cast<size_t>(count) + seeds.size();
  while (out.size() < want && out.size() < static_cast<size_t>(nv)) {
    const auto far = std::max_element(dist.begin(), dist.end()) - dist.begin();
    if (!(dist[static_cast<size_t>(far)] > 0)) break;
    out.push_back(static_cast<int>(far));
    add(static_cast<int>(far));
  }
  return out;
}

}  // namespace atlas::landmarks

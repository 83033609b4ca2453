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

}  // namespace atlas::landmarks

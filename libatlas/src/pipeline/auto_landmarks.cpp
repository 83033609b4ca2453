// Automatic landmarks between two meshes (see auto_landmarks.h).
#include "atlas/pipeline/auto_landmarks.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/sha256.h"
#include "atlas/landmarks/orientation_vote.h"
#include "atlas/param/spherical_embedding.h"
#include "atlas/pipeline/feature_maps.h"

namespace atlas::pipeline {
namespace {

// The dense orientation vote (landmarks/orientation_vote.h) of every configuration, with the
// landmarks' distance fields as the fields and the HKS descriptors as the signature; the
// configurations are ranked again by error - orientation_weight x vote. A left-right swap of a
// symmetric shape's landmarks keeps the distances (so `error`) but reverses the vote's sign.
void rank_by_orientation(const mesh::TriMesh& a_mesh, const MatchingShape& a, const std::vector<int>& a_landmarks,
                         const mesh::TriMesh& b_mesh, const MatchingShape& b, const landmarks::MatchOptions& opts,
                         landmarks::MatchResult& r) {
  // B's fields: one per distinct vertex of the configurations
  std::vector<int> b_vertices;
  for (const auto& c : r.configurations)
    for (int v : c.vertices)
      if (std::find(b_vertices.begin(), b_vertices.end(), v) == b_vertices.end()) b_vertices.push_back(v);
  std::vector<std::vector<int>> columns;
  for (const auto& c : r.configurations) {
    std::vector<int> col;
    for (int v : c.vertices)
      col.push_back(static_cast<int>(std::find(b_vertices.begin(), b_vertices.end(), v) - b_vertices.begin()));
    columns.push_back(std::move(col));
  }
  // about 300 samples of A, every k-th vertex (deterministic, spread like the mesh's vertices)
  const int na = static_cast<int>(a_mesh.V.rows()), step = std::max(1, na / 300);
  std::vector<int> samples;
  for (int v = step / 2; v < na; v += step) samples.push_back(v);
  const std::vector<double> votes = landmarks::orientation_votes(
      a_mesh, landmark_distance_features(a_mesh, a_landmarks), a.shape.signature, samples, b_mesh,
      landmark_distance_features(b_mesh, b_vertices), b.shape.signature, columns);
  for (size_t k = 0; k < r.configurations.size(); ++k) {
    auto& c = r.configurations[k];
    c.orientation = votes[k];
    c.cost = c.error - opts.orientation_weight * votes[k];
  }
  std::stable_sort(r.configurations.begin(), r.configurations.end(),
                   [](const landmarks::MatchConfiguration& x, const landmarks::MatchConfiguration& y) { return x.cost < y.cost; });
}

}  // namespace

MatchingShape prepare_matching_shape(const mesh::TriMesh& mesh, const landmarks::DetectOptions& detect) {
  MatchingShape m;
  auto t0 = std::chrono::steady_clock::now();
  m.shape.sphere = param::embed_on_sphere(mesh);
  auto t1 = std::chrono::steady_clock::now();
  m.detected = landmarks::detect_landmarks(mesh, detect);
  m.shape.signature = landmarks::hks_descriptor(m.detected.spectrum);
  m.area = m.detected.spectrum.area;
  auto t2 = std::chrono::steady_clock::now();
  m.seconds_embed = std::chrono::duration<double>(t1 - t0).count();
  m.seconds_spectrum = std::chrono::duration<double>(t2 - t1).count();
  return m;
}

landmarks::MatchResult match_shapes(const mesh::TriMesh& a_mesh, const MatchingShape& a, const std::vector<int>& a_landmarks,
                                    const mesh::TriMesh& b_mesh, const MatchingShape& b, const landmarks::MatchOptions& opts,
                                    int pool_fps) {
  if (!(opts.orientation_weight >= 0) || !std::isfinite(opts.orientation_weight))
    throw InvalidArgument("match_shapes: orientation_weight must be finite and >= 0");
  std::vector<int> pool = landmarks::farthest_points(b_mesh, pool_fps, b.detected.vertices);
  std::sort(pool.begin(), pool.end());
  pool.erase(std::unique(pool.begin(), pool.end()), pool.end());
  // geodesic distances among the landmarks and among the pool, in units of sqrt(area)
  landmarks::MatchDistances geo{landmarks::edge_distance_matrix(a_mesh, a_landmarks) / std::sqrt(a.area),
                                landmarks::edge_distance_matrix(b_mesh, pool) / std::sqrt(b.area)};
  landmarks::MatchResult r = landmarks::match_landmarks(a.shape, a_landmarks, b.shape, pool, opts, {}, &geo);
  if (opts.orientation_weight > 0 && r.configurations.size() > 1) rank_by_orientation(a_mesh, a, a_landmarks, b_mesh, b, opts, r);
  // The pool is coarse (farthest-point samples about 0.15 sqrt(area) apart, plus the HKS maxima),
  // while A's landmarks may lie anywhere: the best configuration is refined by moving every landmark,
  // in turn, to the vertex near its pool point whose geodesic distances to the other landmarks'
  // partners best match A's (trilateration; two rounds); landmarks on B's HKS maxima stay. The
  // ranking is kept.
  const double unit_b = std::sqrt(b.area), reach = 0.2 * unit_b;
  const int n = static_cast<int>(a_landmarks.size());
  for (auto& c : r.configurations) {
    if (&c != &r.configurations.front()) break;  // the best only (it costs up to 5n Dijkstras)
    // the partners' distance fields, kept up to date as landmarks move (round 2 reuses round 1's)
    std::vector<Eigen::VectorXd> from(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j)
      from[static_cast<size_t>(j)] = landmarks::edge_distances(b_mesh, c.vertices[static_cast<size_t>(j)], 1e300) / unit_b;
    for (int round = 0; round < 2; ++round) {
      for (int i = 0; i < n; ++i) {
        // a landmark on one of B's HKS maxima stays: a maximum is a precise feature, the
        // farthest-point samples are not
        const auto& mx = b.detected.vertices;
        if (std::find(mx.begin(), mx.end(), c.vertices[static_cast<size_t>(i)]) != mx.end()) continue;
        const Eigen::VectorXd near = landmarks::edge_distances(b_mesh, c.vertices[static_cast<size_t>(i)], reach);
        double best = 1e300;
        int best_v = c.vertices[static_cast<size_t>(i)];
        for (Eigen::Index v = 0; v < near.size(); ++v) {
          if (!std::isfinite(near[v])) continue;
          // landmarks stay on distinct vertices (as in the configurations)
          if (v != c.vertices[static_cast<size_t>(i)] &&
              std::find(c.vertices.begin(), c.vertices.end(), static_cast<int>(v)) != c.vertices.end())
            continue;
          double cost = 0;
          for (int j = 0; j < n; ++j) {
            if (j == i) continue;
            const double da = geo.a(i, j), db = from[static_cast<size_t>(j)][v];
            cost += std::abs(da - db) / std::max(0.5 * (da + db), 1e-12);
          }
          if (cost < best) best = cost, best_v = static_cast<int>(v);
        }
        if (best_v == c.vertices[static_cast<size_t>(i)]) continue;
        c.vertices[static_cast<size_t>(i)] = best_v;
        from[static_cast<size_t>(i)] = landmarks::edge_distances(b_mesh, best_v, 1e300) / unit_b;
      }
    }
  }
  return r;
}

LandmarkTemplate read_landmark_template(const std::string& mesh_path, const std::string& landmark_path,
                                        const MeshInputOptions& opts) {
  LandmarkTemplate t;
  t.mesh_path = mesh_path;
  t.landmark_path = landmark_path;
  if (landmark_path.empty()) throw IoError(mesh_path, "a landmark template needs its landmark file");
  MeshInput in = read_mesh_input(mesh_path, landmark_path, opts);
  if (in.landmarks.size() < 4)
    throw IoError(landmark_path, std::to_string(in.landmarks.size()) +
                                     " landmarks: a template needs at least 4 (3 fix a Mobius map, the others test it)");
  t.sha256 = sha256_hex(read_file(mesh_path));
  t.mesh = std::move(in.mesh);
  t.landmarks = std::move(in.landmarks);
  return t;
}

LandmarkTemplate load_landmark_template(const std::string& mesh_path, const std::string& landmark_path,
                                        const MeshInputOptions& opts) {
  LandmarkTemplate t = read_landmark_template(mesh_path, landmark_path, opts);
  t.shape = prepare_matching_shape(t.mesh);
  return t;
}

CarriedLandmarks carry_landmarks(const LandmarkTemplate& t, const mesh::TriMesh& target, const std::string& source,
                                 const landmarks::MatchOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  CarriedLandmarks c;
  const MatchingShape b = prepare_matching_shape(target);
  c.match = match_shapes(t.mesh, t.shape, t.landmarks.vertices(), target, b, opts);
  if (c.match.configurations.empty())
    throw IoError(source, "no landmark configuration found (too few distinct candidates)");
  const landmarks::MatchConfiguration& best = c.match.configurations.front();
  c.cost = best.cost;
  c.margin = c.match.configurations.size() > 1 ? c.match.configurations[1].cost - best.cost : INFINITY;
  c.set.source = source;
  c.set.mirror_pairs = t.landmarks.mirror_pairs;
  for (int i = 0; i < t.landmarks.size(); ++i) {
    landmarks::Landmark l;
    l.vertex = best.vertices[static_cast<size_t>(i)];
    l.name = t.landmarks.items[static_cast<size_t>(i)].name;
    l.position = target.V.row(l.vertex).transpose();
    c.set.items.push_back(l);
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace atlas::pipeline

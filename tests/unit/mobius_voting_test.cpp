// Landmark matching by Mobius voting against planted truths: (1) a shape and a copy whose vertex
// order is permuted and whose sphere is moved by a Mobius map (a rotation composed with a
// dilation): every landmark is recovered exactly, first configuration; (2) two poses of the
// synthetic creature on the same icosphere (vertex k corresponds to vertex k), each embedded on
// S^2 on its own: the best configuration puts the detected tips within 0.05 sqrt(area) of their
// true partners (left and right not swapped).
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <random>

#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/mobius_voting.h"
#include "atlas/pipeline/auto_landmarks.h"
#include "atlas/synth/shapes.h"

using namespace atlas;

TEST_CASE("mobius voting: a permuted copy", "[landmarks][mobius]") {
  const synth::SyntheticMesh c = synth::sample_mesh(synth::creature(), 3);
  const mesh::TriMesh& m = c.mesh;
  const landmarks::DetectedLandmarks d = landmarks::detect_landmarks(m);
  REQUIRE(d.vertices.size() >= 4);
  landmarks::MatchShape a{c.on_sphere, landmarks::hks_descriptor(d.spectrum)};
  // B: vertex i of B is vertex perm[i] of A; its sphere is A's moved by a rotation and a
  // dilation of the Riemann sphere (z -> 1.7 z after stereographic projection), both Mobius maps
  const int nv = static_cast<int>(m.V.rows());
  std::vector<int> perm(static_cast<size_t>(nv));
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(3));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  landmarks::MatchShape b{Points(nv, 3), Eigen::MatrixXd(nv, a.signature.cols())};
  std::vector<int> inv(static_cast<size_t>(nv));
  for (int i = 0; i < nv; ++i) {
    Eigen::Vector3d s = R * a.sphere.row(perm[static_cast<size_t>(i)]).transpose();
    const double k = 1.7;  // dilation: (x, y) scale by k in the plane
    const double zx = s.x() / (1 - s.z()) * k, zy = s.y() / (1 - s.z()) * k, r2 = zx * zx + zy * zy;
    if (s.z() < 1 - 1e-12) s = Eigen::Vector3d(2 * zx, 2 * zy, r2 - 1) / (r2 + 1);
    b.sphere.row(i) = s.transpose();
    b.signature.row(i) = a.signature.row(perm[static_cast<size_t>(i)]);
    inv[static_cast<size_t>(perm[static_cast<size_t>(i)])] = i;
  }
  std::vector<int> pool;
  for (int i = 0; i < nv; i += 37) pool.push_back(i);  // sparse samples, plus the true partners
  for (int v : d.vertices) pool.push_back(inv[static_cast<size_t>(v)]);
  std::vector<int> samples;  // A's samples for the error: the same sparse vertices
  for (int i = 0; i < nv; i += 37) samples.push_back(perm[static_cast<size_t>(i)]);
  const landmarks::MatchResult r = landmarks::match_landmarks(a, d.vertices, b, pool, {}, samples);
  REQUIRE(!r.configurations.empty());
  for (size_t i = 0; i < d.vertices.size(); ++i) CHECK(r.configurations[0].vertices[i] == inv[static_cast<size_t>(d.vertices[i])]);
  CHECK_THROWS_AS(landmarks::match_landmarks(a, {d.vertices[0], d.vertices[1]}, b, pool), InvalidArgument);
}

TEST_CASE("mobius voting: two creature poses", "[landmarks][mobius][slow]") {
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {50.0, 45.0, -40.0, -35.0};
  bent.tail_bend_deg = -30;
  bent.neck_bend_deg = 20;
  const synth::SyntheticMesh ca = synth::sample_mesh(synth::creature(), 4), cb = synth::sample_mesh(synth::creature(bent), 4);
  REQUIRE(ca.mesh.V.rows() == cb.mesh.V.rows());
  const pipeline::MatchingShape a = pipeline::prepare_matching_shape(ca.mesh), b = pipeline::prepare_matching_shape(cb.mesh);
  const landmarks::MatchResult r = pipeline::match_shapes(ca.mesh, a, a.detected.vertices, cb.mesh, b);
  REQUIRE(!r.configurations.empty());
  const double tol = 0.05 * std::sqrt(b.area);
  int near = 0;
  for (size_t i = 0; i < a.detected.vertices.size(); ++i) {
    const int truth = a.detected.vertices[i], got = r.configurations[0].vertices[i];
    const Eigen::VectorXd dist = landmarks::edge_distances(cb.mesh, truth, 10 * tol);
    INFO("landmark " << i << ": truth " << truth << ", got " << got << ", distance " << dist[got] / std::sqrt(b.area));
    CHECK(dist[got] < tol);
    near += dist[got] < tol;
  }
  CHECK(near == static_cast<int>(a.detected.vertices.size()));
}

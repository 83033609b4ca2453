// The orientation vote of landmark configurations against truths: (1) exact: a shape against
// itself votes +1 and against its mirror image (vertex k <-> its reflection, the faces reversed to
// keep the normals outward) -1, with fields and signature that the reflection keeps bit for bit;
// (2) the case it is for: two poses of the left-right symmetric creature, whose landmark swap
// (left feet <-> right feet) keeps every landmark distance, vote for the true configuration and
// against the swap; the same on 1 and 2 threads; (3) bad input.
#include <catch2/catch.hpp>
#include <omp.h>

#include <cmath>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/orientation_vote.h"
#include "atlas/synth/shapes.h"

using namespace atlas;

namespace {

// Euclidean distances from given points (#V x n): smooth fields that a reflection of the mesh and
// the points keeps exactly
Eigen::MatrixXd distances_from(const mesh::TriMesh& m, const Points& points) {
  Eigen::MatrixXd d(m.V.rows(), points.rows());
  for (Eigen::Index j = 0; j < points.rows(); ++j) d.col(j) = (m.V.rowwise() - points.row(j)).rowwise().norm();
  return d;
}

std::vector<int> every_kth(Eigen::Index n, int k) {
  std::vector<int> s;
  for (int v = 0; v < n; v += k) s.push_back(v);
  return s;
}

}  // namespace

TEST_CASE("orientation vote: a shape against itself and against its mirror image", "[landmarks][orientation]") {
  const synth::SyntheticMesh c = synth::sample_mesh(synth::creature(), 3);
  const mesh::TriMesh& a = c.mesh;
  mesh::TriMesh b = a;  // reflected in y (x, y, z) -> (x, -y, z), faces reversed: outward again
  b.V.col(1) *= -1;
  b.F.col(1).swap(b.F.col(2));
  Points lm(static_cast<Eigen::Index>(c.landmark_vertices.size()), 3), lm_b(lm.rows(), 3);
  for (Eigen::Index j = 0; j < lm.rows(); ++j) {
    lm.row(j) = a.V.row(c.landmark_vertices[static_cast<size_t>(j)]);
    lm_b.row(j) = b.V.row(c.landmark_vertices[static_cast<size_t>(j)]);
  }
  const Eigen::MatrixXd fa = distances_from(a, lm), fb = distances_from(b, lm_b);
  REQUIRE((fa - fb).cwiseAbs().maxCoeff() == 0.0);  // the reflection keeps the fields exactly
  const Eigen::MatrixXd sig = a.V.col(2);            // and the height
  std::vector<int> identity(static_cast<size_t>(lm.rows()));
  for (size_t j = 0; j < identity.size(); ++j) identity[j] = static_cast<int>(j);
  const std::vector<int> samples = every_kth(a.V.rows(), 7);
  // against itself every sample finds its own vertex (cost exactly 0) on the same-sense sheet:
  // vote exactly (opp - 0) / (opp + 0) = 1; against the mirror image the same vertex has the
  // opposite sense: exactly -1. 1e-12 allows for nothing but the mean's round-off.
  const auto self = landmarks::orientation_votes(a, fa, sig, samples, a, fa, sig, {identity});
  const auto mirror = landmarks::orientation_votes(a, fa, sig, samples, b, fb, sig, {identity});
  REQUIRE(self.size() == 1);
  REQUIRE(mirror.size() == 1);
  CHECK(self[0] == Approx(1.0).margin(1e-12));
  CHECK(mirror[0] == Approx(-1.0).margin(1e-12));
}

TEST_CASE("orientation vote: the left-right swap of a symmetric creature", "[landmarks][orientation]") {
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {50.0, 45.0, -40.0, -35.0};
  bent.tail_bend_deg = -30;
  bent.neck_bend_deg = 20;
  const synth::SyntheticShape shape = synth::creature();
  const synth::SyntheticMesh ca = synth::sample_mesh(shape, 4), cb = synth::sample_mesh(synth::creature(bent), 4);
  REQUIRE(ca.mesh.V.rows() == cb.mesh.V.rows());  // vertex k corresponds to vertex k
  const std::vector<int>& lm = ca.landmark_vertices;
  // the fields: geodesic distances along the edges from the landmarks (in sqrt(area)), in the
  // true order on B; the signature: the multi-scale HKS
  auto fields = [&](const mesh::TriMesh& m, double area) {
    Eigen::MatrixXd d(m.V.rows(), static_cast<Eigen::Index>(lm.size()));
    for (size_t j = 0; j < lm.size(); ++j) d.col(static_cast<Eigen::Index>(j)) = landmarks::edge_distances(m, lm[j], 1e300) / std::sqrt(area);
    return d;
  };
  const landmarks::DetectedLandmarks da = landmarks::detect_landmarks(ca.mesh), db = landmarks::detect_landmarks(cb.mesh);
  const Eigen::MatrixXd fa = fields(ca.mesh, da.spectrum.area), fb = fields(cb.mesh, db.spectrum.area);
  const Eigen::MatrixXd sa = landmarks::hks_descriptor(da.spectrum), sb = landmarks::hks_descriptor(db.spectrum);
  std::vector<int> truth(lm.size()), swap(lm.size());
  for (size_t j = 0; j < lm.size(); ++j) truth[j] = swap[j] = static_cast<int>(j);
  for (const auto& [l, r] : shape.mirror_pairs) std::swap(swap[static_cast<size_t>(l)], swap[static_cast<size_t>(r)]);
  REQUIRE(swap != truth);
  const std::vector<int> samples = every_kth(ca.mesh.V.rows(), 9);
  set_adaptive_threads(false);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = landmarks::orientation_votes(ca.mesh, fa, sa, samples, cb.mesh, fb, sb, {truth, swap});
  omp_set_num_threads(2);
  const auto two = landmarks::orientation_votes(ca.mesh, fa, sa, samples, cb.mesh, fb, sb, {truth, swap});
  omp_set_num_threads(before);
  set_adaptive_threads(true);
  REQUIRE(one.size() == 2);
  CHECK(one == two);  // bit for bit
  INFO("vote for the truth " << one[0] << ", for the swap " << one[1]);
  // The swap keeps the landmark distances, so only the sense tells them apart: the truth must win
  // clearly, by more than a third of the vote's range on each side (TOSCA's david gives +-0.11 to
  // 0.18, a shape with less front-back contrast than the creature's legs and belly).
  CHECK(one[0] > 0.33);
  CHECK(one[1] < -0.33);
}

TEST_CASE("orientation vote: bad input", "[landmarks][orientation]") {
  const synth::SyntheticMesh c = synth::sample_mesh(synth::creature(), 2);
  const mesh::TriMesh& m = c.mesh;
  const Eigen::MatrixXd f = m.V.leftCols(2), sig = m.V.col(2);
  const std::vector<int> s = {0, 1, 2};
  CHECK_NOTHROW(landmarks::orientation_votes(m, f, sig, s, m, f, sig, {{0, 1}}));
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f.leftCols(1), sig, s, m, f, sig, {{0}}), InvalidArgument);  // one field
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f, sig, {0, 1 << 30}, m, f, sig, {{0, 1}}), InvalidArgument);  // sample
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f, sig, s, m, f, sig, {{0, 2}}), InvalidArgument);  // column
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f, sig, s, m, f, sig, {{0}}), InvalidArgument);     // one column short
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f.topRows(5), sig, s, m, f, sig, {{0, 1}}), InvalidArgument);  // rows
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f, sig, s, m, f, m.V.leftCols(2), {{0, 1}}), InvalidArgument);  // signature
  landmarks::OrientationVoteOptions o;
  o.min_sine = 1.5;
  CHECK_THROWS_AS(landmarks::orientation_votes(m, f, sig, s, m, f, sig, {{0, 1}}, o), InvalidArgument);
}

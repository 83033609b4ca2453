// The Laplace-Beltrami operator, its spectrum, the heat kernel signature and its maxima, against
// truths: the sphere's spectrum 4 pi l (l + 1) at unit area with multiplicity 2l + 1, linear
// precision of the cotangent stiffness on a flat patch, residuals and M-orthonormality of the
// eigenpairs, scale invariance of the HKS, and maxima planted at known tips (a prolate
// ellipsoid, the synthetic creature's feet, head and tail).
#include <catch2/catch.hpp>

#include <cmath>

#include "atlas/landmarks/hks.h"
#include "atlas/mesh/cotan_laplacian.h"
#include "atlas/mesh/laplace_beltrami.h"
#include "atlas/synth/shapes.h"

using namespace atlas;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST_CASE("cotan stiffness: kernel, symmetry, linear precision", "[laplace]") {
  // a flat 6 x 6 patch of a jittered grid: S x = 0 at interior vertices for any linear function
  // (the cotangent Laplacian reproduces linear functions exactly), constants in the kernel
  mesh::TriMesh m;
  const int n = 6;
  m.V.resize(n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      m.V.row(i * n + j) << i + 0.2 * std::sin(3.0 * i + j), j + 0.2 * std::cos(i - 2.0 * j), 0;
  m.F.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      m.F.row(f++) << i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1;
      m.F.row(f++) << i * n + j, (i + 1) * n + j + 1, i * n + j + 1;
    }
  const mesh::CotanLaplacian L = mesh::cotan_laplacian(m);
  const Eigen::MatrixXd S(L.stiffness);
  // 1e-12: a few dozen rounded operations on O(1) weights
  CHECK((S - S.transpose()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((S * Eigen::VectorXd::Ones(n * n)).cwiseAbs().maxCoeff() < 1e-12);
  const Eigen::VectorXd lin = 0.7 * m.V.col(0) - 1.3 * m.V.col(1);
  const Eigen::VectorXd r = S * lin;
  for (int i = 1; i + 1 < n; ++i)
    for (int j = 1; j + 1 < n; ++j) CHECK(std::abs(r[i * n + j]) < 1e-11);
  // the lumped mass adds up to the area (the jittered patch's area, by the shoelace sum of faces)
  double area = 0;
  for (int k = 0; k < m.F.rows(); ++k)
    area += 0.5 * (m.V.row(m.F(k, 1)) - m.V.row(m.F(k, 0))).cross(m.V.row(m.F(k, 2)) - m.V.row(m.F(k, 0))).norm();
  CHECK(L.area == Approx(area).epsilon(1e-12));
}

TEST_CASE("laplace spectrum of a sphere", "[laplace]") {
  const mesh::TriMesh m = synth::icosphere(5);  // 10242 vertices
  const int K = 36;                             // l = 0..5: 1 + 3 + 5 + 7 + 9 + 11
  const mesh::LaplaceSpectrum s = mesh::laplace_spectrum(m, K);
  REQUIRE(s.converged);
  REQUIRE(s.values.size() == K);
  // eigenvalues at unit area: 4 pi l (l + 1), multiplicity 2l + 1; within 2% (the acceptance
  // bound; the icosphere's discretisation error is about 0.1% at l = 5)
  int idx = 0;
  for (int l = 0; l <= 5; ++l)
    for (int k = 0; k < 2 * l + 1; ++k, ++idx) {
      INFO("l = " << l << ", eigenvalue " << idx << " = " << s.values[idx]);
      if (l == 0) CHECK(std::abs(s.values[idx]) < 1e-8);
      else CHECK(s.values[idx] / (4 * kPi * l * (l + 1)) == Approx(1.0).epsilon(0.02));
    }
  // residuals ||S phi - lambda M phi|| relative to max(lambda, 1) ||M phi|| (the scale of both
  // terms; 1 for the constant mode, whose lambda is 0): 1e-8 (Spectra's tolerance 1e-10 on the
  // shift-inverted Ritz values, amplified by the spread of the spectrum)
  const mesh::CotanLaplacian L = mesh::cotan_laplacian(m);
  const Eigen::VectorXd mass = L.mass / L.area;
  for (int i = 0; i < K; ++i) {
    const Eigen::VectorXd phi = s.vectors.col(i);
    const Eigen::VectorXd Sphi = L.stiffness * phi, Mphi = mass.cwiseProduct(phi);
    const double res = (Sphi - s.values[i] * Mphi).norm() / (std::max(std::abs(s.values[i]), 1.0) * Mphi.norm());
    INFO("eigenpair " << i);
    CHECK(res < 1e-8);
  }
  // M-orthonormal: Phi^T M Phi = I within 1e-9
  const Eigen::MatrixXd G = s.vectors.transpose() * mass.asDiagonal() * s.vectors;
  CHECK((G - Eigen::MatrixXd::Identity(K, K)).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("laplace spectrum: bad input", "[laplace]") {
  const mesh::TriMesh m = synth::icosphere(1);
  CHECK_THROWS_AS(mesh::laplace_spectrum(m, 0), InvalidArgument);
  CHECK_THROWS_AS(mesh::laplace_spectrum(m, static_cast<int>(m.V.rows())), InvalidArgument);
  CHECK_THROWS_AS(mesh::laplace_spectrum(m, 4, 0.0), InvalidArgument);
  CHECK_THROWS_AS(mesh::cotan_laplacian(mesh::TriMesh{}), InvalidArgument);
}

TEST_CASE("HKS is scale invariant", "[laplace][hks]") {
  const mesh::TriMesh m = synth::sample_mesh(synth::ellipsoid(1.6, 1.0, 0.8), 3).mesh;
  mesh::TriMesh big = m;
  big.V *= 3.7;
  const auto a = mesh::laplace_spectrum(m, 30), b = mesh::laplace_spectrum(big, 30);
  REQUIRE(a.converged);
  REQUIRE(b.converged);
  const Eigen::VectorXd ha = landmarks::heat_kernel_signature(a, 0.1), hb = landmarks::heat_kernel_signature(b, 0.1);
  // 1e-7 relative: the two solves differ only by rounding (the scaled mesh has the same unit-area
  // operators), amplified by near-degenerate eigenvalues whose vectors mix (the HKS sums them)
  CHECK((ha - hb).cwiseAbs().maxCoeff() < 1e-7 * ha.cwiseAbs().maxCoeff());
}

TEST_CASE("HKS maxima: the tips of a prolate ellipsoid", "[laplace][hks]") {
  // semi-axes 2, 1, 1: the heat stays longest at the two ends of the long axis, (+-2, 0, 0)
  const mesh::TriMesh m = synth::sample_mesh(synth::ellipsoid(2.0, 1.0, 1.0), 4).mesh;
  landmarks::DetectOptions o;
  o.eigenpairs = 40;
  const landmarks::DetectedLandmarks d = landmarks::detect_landmarks(m, o);
  REQUIRE(d.vertices.size() == 2);
  CHECK(d.truncation < 1e-6);
  for (int v : d.vertices) {
    INFO("vertex " << v << " at " << m.V.row(v));
    // within one edge of the tip (the level-4 icosphere's edges are about 0.08 x 2 here)
    CHECK((m.V.row(v).cwiseAbs() - Eigen::RowVector3d(2, 0, 0)).norm() < 0.2);
  }
  CHECK(m.V(d.vertices[0], 0) * m.V(d.vertices[1], 0) < 0);  // one at each end
}

TEST_CASE("HKS maxima: a creature's feet, head and tail", "[laplace][hks]") {
  const synth::SyntheticMesh c = synth::sample_mesh(synth::creature(), 4);
  landmarks::DetectOptions o;
  o.count = 10;
  const landmarks::DetectedLandmarks d = landmarks::detect_landmarks(c.mesh, o);
  const double unit = std::sqrt(d.spectrum.area);
  // each of the 6 planted tips has a detected landmark within 0.1 sqrt(area) (Euclidean; the tips
  // are protrusions, so this is also the geodesic distance up to a few percent); at most 2 more
  // maxima than tips (a creature's hips and shoulders can show weak ones)
  int found = 0;
  for (int t : c.landmark_vertices) {
    double best = 1e300;
    for (int v : d.vertices) best = std::min(best, (c.mesh.V.row(v) - c.mesh.V.row(t)).norm());
    INFO("tip " << t << ": nearest detected " << best / unit << " sqrt(area)");
    CHECK(best < 0.1 * unit);
    found += best < 0.1 * unit;
  }
  CHECK(found == 6);
  CHECK(d.vertices.size() <= 8);
}

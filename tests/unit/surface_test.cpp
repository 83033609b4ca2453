// Surfaces on the grid: area factor, area, centroid, normalisation, q-maps, and the isometry of
// the reparameterisation action on q-maps.
#include <cmath>
#include <numbers>
#include <random>

#include "atlas/basis/tangent_basis.h"
#include "atlas/qmap/surface.h"
#include "atlas/shape_space/pre_shape.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
using atlas::sphere::Grid;

namespace {
constexpr double kPi = std::numbers::pi;

// For the unit sphere the central differences of sin/cos lose the factors sin(h)/h, so
// |a| = (sin dtheta / dtheta)(sin dphi / dphi) exactly, i.e. 1 - (dtheta^2 + dphi^2)/6 + O(h^4).
double sphere_fd_factor(const Grid& g) {
  return std::sin(g.dtheta()) / g.dtheta() * std::sin(g.dphi()) / g.dphi();
}

// A random smooth diffeomorphism of S^2: the time-1 flow of a random low-degree tangent field,
// integrated with small exponential-map steps (midpoint rule) using analytic field values.
Points random_diffeo(const Points& pts, int L, double amplitude, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd;
  const int M = basis::tangent_basis_size(L);
  Eigen::VectorXd c(M);
  for (int i = 0; i < M; ++i) c[i] = nd(rng);
  c *= amplitude / c.norm();
  Points x = pts;
  const int steps = 20;
  const double dt = 1.0 / steps;
  auto velocity = [&](const Points& p) {
    const Eigen::VectorXd flat = basis::tangent_fields_at(L, p) * c;
    return Points(Eigen::Map<const Points>(flat.data(), p.rows(), 3));
  };
  for (int s = 0; s < steps; ++s) {
    const Points v1 = velocity(x);
    Points mid(x.rows(), 3);
    for (int i = 0; i < x.rows(); ++i) mid.row(i) = sphere::exp_map(x.row(i), 0.5 * dt * v1.row(i).transpose());
    const Points v2 = velocity(mid);
    for (int i = 0; i < x.rows(); ++i) {
      Vec3 xi = x.row(i);
      Vec3 vi = v2.row(i).transpose();
      vi -= vi.dot(xi) * xi;  // transport approximation: project onto T_x S^2
      x.row(i) = sphere::exp_map(xi, dt * vi);
    }
  }
  return x;
}
}  // namespace

TEST_CASE("unit sphere: |a| = 1, q = s and area 4 pi up to the discretisation", "[qmap]") {
  for (int nt : {36, 72, 144}) {
    const Grid g(nt, 2 * nt);
    const Points f = g.points();
    const Eigen::VectorXd af = qmap::area_factor(g, f);
    const double expect = sphere_fd_factor(g);
    INFO("grid " << nt << ": |a| - 1 = " << af.maxCoeff() - 1);
    CHECK((af.array() - expect).abs().maxCoeff() < 1e-12);  // exact discrete value
    CHECK(std::abs(af.maxCoeff() - 1) < (g.dtheta() * g.dtheta() + g.dphi() * g.dphi()) / 6 * 1.01);
    const Points q = qmap::q_map(g, f);
    CHECK(test::max_abs_diff(q, f) < 1 - std::sqrt(expect) + 1e-12);
    CHECK(qmap::surface_area(g, f) == Approx(4 * kPi * expect).epsilon(1e-12));
    CHECK(std::abs(qmap::surface_area(g, f) / (4 * kPi) - 1) < (nt >= 72 ? 1e-3 : 4e-3));
  }
}

TEST_CASE("ellipsoid closed-form area: formula agrees with a fine quadrature", "[qmap]") {
  CHECK(synth::ellipsoid_area(2, 2, 2) == Approx(16 * kPi).epsilon(1e-14));
  // a very fine grid (1000 x 2000) has relative error ~ h^2 / 6 ~ 2e-6: the formula must agree
  const Grid fine(1000, 2000);
  for (auto abc : {std::array<double, 3>{1, 0.7, 0.4}, {1.3, 1.3, 0.5}, {0.5, 0.5, 2.0}}) {
    const auto e = synth::ellipsoid(abc[0], abc[1], abc[2]);
    const double quad = qmap::surface_area(fine, synth::sample_grid(fine, e));
    CHECK(std::abs(quad / synth::ellipsoid_area(abc[0], abc[1], abc[2]) - 1) < 1e-5);
  }
}

TEST_CASE("ellipsoid area on the default grid within 1e-3 and converging at second order", "[qmap]") {
  const double a = 1.0, b = 0.7, c = 0.4;
  const double exact = synth::ellipsoid_area(a, b, c);
  const auto e = synth::ellipsoid(a, b, c);
  double prev = 0;
  for (int nt : {36, 72, 144}) {
    const Grid g(nt, 2 * nt);
    const double rel = std::abs(qmap::surface_area(g, synth::sample_grid(g, e)) / exact - 1);
    INFO("grid " << nt << " x " << 2 * nt << ": relative area error " << rel);
    if (nt == 72) {
      CHECK(rel < 1e-3);
      WARN("ellipsoid (1, 0.7, 0.4) area, default grid: relative error " << rel);
    }
    if (prev > 0) CHECK(prev / rel > 3.0);
    prev = rel;
  }
}

TEST_CASE("centroid and normalisation", "[qmap]") {
  const Grid g;
  const auto e = synth::ellipsoid(1.0, 0.6, 0.5);
  Points f = synth::sample_grid(g, e);
  const Vec3 shift(0.3, -2.0, 5.0);
  f = (3.0 * f).rowwise() + shift.transpose();
  // the grid is symmetric under s -> -s, so the centroid of a centred ellipsoid is exact
  CHECK((qmap::centroid(g, f) - shift).norm() < 1e-12);
  qmap::Normalisation info;
  const Points n = qmap::normalise(g, f, &info);
  CHECK(qmap::surface_area(g, n) == Approx(1.0).epsilon(1e-12));
  CHECK(qmap::centroid(g, n).norm() < 1e-12);
  CHECK((info.centroid - shift).norm() < 1e-12);
  CHECK(info.scale == Approx(std::sqrt(qmap::surface_area(g, f))));
  Points bad = f;
  bad(7, 1) = std::nan("");
  CHECK_THROWS_AS(qmap::normalise(g, bad), NumericalError);
  // near the origin: exactly (f - c) / sqrt(A), one pass (the bits every distance was computed with)
  const Points one = (f.rowwise() - qmap::centroid(g, f).transpose()) / std::sqrt(qmap::surface_area(g, f));
  CHECK((n.array() == one.array()).all());
}

TEST_CASE("normalisation far from the origin: centroid 0 to round-off relative to the size, a pre-shape", "[qmap]") {
  const Grid g(24, 48);
  const auto e = synth::ellipsoid(1.0, 0.6, 0.5);
  const Points base = synth::sample_grid(g, e);
  for (double far : {1e6, 3e8, 1e9, 1e12}) {
    INFO("translated by " << far);
    const Vec3 shift(far, -0.7 * far, 0.3 * far);
    const Points f = base.rowwise() + shift.transpose();
    qmap::Normalisation info;
    const Points n = qmap::normalise(g, f, &info);
    // the coordinates keep about 16 - log10(far) digits, so the shape is known to u far / size;
    // the centroid is removed to round-off of the normalised size (1e-14), not to u far
    CHECK(qmap::centroid(g, n).norm() < 1e-14);
    CHECK(qmap::surface_area(g, n) == Approx(1.0).epsilon(1e-12));
    CHECK((info.centroid - shift).norm() < 1e-15 * far * 10);
    CHECK_NOTHROW(shape_space::PreShape(std::make_shared<const Grid>(g), n));
  }
}

TEST_CASE("q-map norms and distances are invariant under a random diffeomorphism", "[qmap]") {
  // (q, gamma) = sqrt(J_gamma) q o gamma is an L2 isometry. Computed here the way the method
  // does it: f o gamma by interpolating the grid surface at gamma(s), then q of that.
  // Both errors (interpolation, finite differences) are O(h^2): the tolerance is stated per
  // grid as relative mismatch, and must shrink by >= 3 when the grid is refined.
  const auto s1 = synth::star_shape({4, 0.15, 3});
  const auto s2 = synth::ellipsoid(1.0, 0.8, 0.6);
  double prev_norm = 0, prev_dist = 0;
  for (int nt : {36, 72, 144}) {
    const Grid g(nt, 2 * nt);
    const Points f1 = qmap::normalise(g, synth::sample_grid(g, s1));
    const Points f2 = qmap::normalise(g, synth::sample_grid(g, s2));
    const Points q1 = qmap::q_map(g, f1), q2 = qmap::q_map(g, f2);
    const Points gam = random_diffeo(g.points(), 3, 1.2, 7);
    const Points q1g = qmap::q_map(g, sphere::interpolate(g, f1, gam));
    const Points q2g = qmap::q_map(g, sphere::interpolate(g, f2, gam));
    const double n0 = sphere::norm(g, q1), n1 = sphere::norm(g, q1g);
    const Points d0 = q1 - q2, d1 = q1g - q2g;
    const double dd0 = sphere::norm(g, d0), dd1 = sphere::norm(g, d1);
    const double en = std::abs(n1 / n0 - 1), ed = std::abs(dd1 / dd0 - 1);
    INFO("grid " << nt << ": |norm ratio - 1| = " << en << ", |distance ratio - 1| = " << ed
                 << " (distance " << dd0 << ")");
    CHECK(en < (nt == 36 ? 2e-2 : nt == 72 ? 5e-3 : 1.5e-3));
    CHECK(ed < (nt == 36 ? 4e-2 : nt == 72 ? 1e-2 : 3e-3));
    if (nt == 72) WARN("diffeomorphism invariance, default grid: norm " << en << ", distance " << ed);
    if (prev_norm > 0) {
      CHECK(prev_norm / en > 2.5);
      CHECK(prev_dist / ed > 2.5);
    }
    prev_norm = en;
    prev_dist = ed;
  }
}

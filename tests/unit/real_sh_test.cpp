// Real spherical harmonics: closed forms, the addition theorem (exact, any degree),
// derivatives against finite differences, and orthonormality under the grid quadrature.
#include <cmath>
#include <numbers>
#include <random>

#include "atlas/basis/real_sh.h"
#include "atlas/sphere/grid.h"
#include "atlas/sphere/s2.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::basis;

namespace {
constexpr double kPi = std::numbers::pi;
// Recurrences in double precision: relative round-off grows slowly with degree.
constexpr double kIdentityTol = 1e-11;
// Central differences with step 1e-5 on functions with derivatives O(l^2): error ~ l^3 h^2 ~ 1e-7.
constexpr double kFdTol = 1e-6;

}  // namespace

TEST_CASE("low-degree harmonics match their closed forms", "[basis]") {
  const Points p = test::random_unit_points(50, 1);
  const Eigen::MatrixXd Y = sh_values(2, p);
  for (int i = 0; i < p.rows(); ++i) {
    const double x = p(i, 0), y = p(i, 1), z = p(i, 2);
    CHECK(Y(i, sh_index(0, 0)) == Approx(0.5 / std::sqrt(kPi)));
    CHECK(Y(i, sh_index(1, 0)) == Approx(std::sqrt(3 / (4 * kPi)) * z));
    CHECK(Y(i, sh_index(1, 1)) == Approx(std::sqrt(3 / (4 * kPi)) * x));   // no Condon-Shortley sign
    CHECK(Y(i, sh_index(1, -1)) == Approx(std::sqrt(3 / (4 * kPi)) * y));
    CHECK(Y(i, sh_index(2, 0)) == Approx(std::sqrt(5 / (16 * kPi)) * (3 * z * z - 1)));
    CHECK(Y(i, sh_index(2, 2)) == Approx(std::sqrt(15 / (16 * kPi)) * (x * x - y * y)));
    CHECK(Y(i, sh_index(2, -2)) == Approx(std::sqrt(15 / (4 * kPi)) * x * y));
  }
}

TEST_CASE("addition theorem holds to degree 60 (stability)", "[basis]") {
  // sum_m Y_lm(s)^2 = (2l+1)/(4 pi) at every point, and sum_m |grad Y_lm|^2 = l(l+1)(2l+1)/(4 pi)
  const int L = 60;
  Points p = test::random_unit_points(40, 2);
  p.row(0) << 0, 0, 1;  // exactly at the poles
  p.row(1) << 0, 0, -1;
  p.row(2) = Vec3(1e-7, 0, 1).normalized();
  const ShDerivatives d = sh_derivatives(L, p);
  for (int i = 0; i < p.rows(); ++i)
    for (int l = 0; l <= L; ++l) {
      double s = 0, g = 0;
      for (int m = -l; m <= l; ++m) {
        s += d.Y(i, sh_index(l, m)) * d.Y(i, sh_index(l, m));
        g += d.d_theta(i, sh_index(l, m)) * d.d_theta(i, sh_index(l, m)) +
             d.d_phi_sin(i, sh_index(l, m)) * d.d_phi_sin(i, sh_index(l, m));
      }
      INFO("point " << i << " degree " << l);
      CHECK(std::abs(s / ((2 * l + 1) / (4 * kPi)) - 1) < kIdentityTol);
      if (l > 0) CHECK(std::abs(g / (l * (l + 1.0) * (2 * l + 1) / (4 * kPi)) - 1) < kIdentityTol);
    }
}

TEST_CASE("analytic derivatives agree with finite differences", "[basis]") {
  const int L = 12;
  const double h = 1e-5;
  for (double theta : {0.3, 1.1, 2.0, 2.9})
    for (double phi : {0.2, 2.5, 5.9}) {
      Points p(5, 3);
      p.row(0) = sphere::from_spherical(theta, phi);
      p.row(1) = sphere::from_spherical(theta + h, phi);
      p.row(2) = sphere::from_spherical(theta - h, phi);
      p.row(3) = sphere::from_spherical(theta, phi + h);
      p.row(4) = sphere::from_spherical(theta, phi - h);
      const ShDerivatives d = sh_derivatives(L, p);
      for (int j = 0; j < sh_count(L); ++j) {
        const double fd_t = (d.Y(1, j) - d.Y(2, j)) / (2 * h);
        const double fd_p = (d.Y(3, j) - d.Y(4, j)) / (2 * h) / std::sin(theta);
        CHECK(std::abs(d.d_theta(0, j) - fd_t) < kFdTol);
        CHECK(std::abs(d.d_phi_sin(0, j) - fd_p) < kFdTol);
      }
    }
}

TEST_CASE("discrete Gram matrix of the harmonics is the identity, error shrinking at second order", "[basis]") {
  // Error of the band quadrature on a product of degree <= 2L polynomials ~ (L dtheta)^2 / 24-ish.
  // Measured on the default 72 x 144 grid for L = 10: see the INFO line; the bound below is
  // (2 L dtheta)^2 / 24 (= 0.013), the leading error term of the midpoint rule for degree 2L.
  const int L = 10;
  double prev = 0;
  for (int nt : {36, 72, 144}) {
    const sphere::Grid g(nt, 2 * nt);
    const Eigen::MatrixXd Y = sh_values(L, g.points());
    const Eigen::MatrixXd G = Y.transpose() * g.weights().asDiagonal() * Y;
    const double err = (G - Eigen::MatrixXd::Identity(G.rows(), G.cols())).cwiseAbs().maxCoeff();
    const double bound = std::pow(2 * L * g.dtheta(), 2) / 24;
    INFO("grid " << nt << " x " << 2 * nt << ": max |G - I| = " << err << " (bound " << bound << ")");
    CHECK(err < bound);
    if (nt == 72) WARN("harmonics Gram, L=10, default grid: max |G - I| = " << err);
    if (prev > 0) CHECK(prev / err > 3.0);
    prev = err;
  }
}

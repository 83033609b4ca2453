// Tangent basis: pointwise identities, orthonormality on the grid, analytic divergence.
#include <cmath>
#include <numbers>
#include <random>

#include "atlas/basis/real_sh.h"
#include "atlas/basis/tangent_basis.h"
#include "atlas/sphere/grid_ops.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::basis;

namespace {
constexpr double kPointwiseTol = 1e-12;  // closed-form identities, double round-off
}  // namespace

TEST_CASE("field numbering is a coarse-to-fine prefix order", "[basis]") {
  CHECK(tangent_basis_size(3) == 30);
  CHECK(tangent_basis_size(10) == 240);
  int k = 0;
  for (int l = 1; l <= 6; ++l)
    for (int m = -l; m <= l; ++m)
      for (FieldKind kind : {FieldKind::Gradient, FieldKind::Curl}) {
        CHECK(field_number(l, m, kind) == k);
        const FieldIndex f = field_index(k);
        CHECK(f.l == l);
        CHECK(f.m == m);
        CHECK(f.kind == kind);
        ++k;
      }
  CHECK(k == tangent_basis_size(6));
}

TEST_CASE("fields are tangent, curl = e_r x grad, and satisfy the vector addition theorem", "[basis]") {
  const int L = 8;
  const sphere::Grid g(24, 48);
  const TangentBasis B(g, L);
  for (int p = 0; p < g.size(); p += 7) {
    const Vec3 s = g.points().row(p);
    for (int l = 1; l <= L; ++l) {
      double sum_g = 0, sum_c = 0;
      for (int m = -l; m <= l; ++m) {
        const int kg = field_number(l, m, FieldKind::Gradient);
        const Vec3 bg = B.fields().col(kg).segment<3>(3 * p);
        const Vec3 bc = B.fields().col(kg + 1).segment<3>(3 * p);
        CHECK(std::abs(bg.dot(s)) < kPointwiseTol);
        CHECK((s.cross(bg) - bc).norm() < kPointwiseTol);
        sum_g += bg.squaredNorm();
        sum_c += bc.squaredNorm();
      }
      // sum_m |grad Y_lm|^2 / (l(l+1)) = (2l+1)/(4 pi)
      CHECK(sum_g == Approx((2 * l + 1) / (4 * std::numbers::pi)).epsilon(1e-11));
      CHECK(sum_c == Approx((2 * l + 1) / (4 * std::numbers::pi)).epsilon(1e-11));
    }
  }
  // evaluation at arbitrary points agrees with the tabulated grid fields
  const Eigen::MatrixXd at = tangent_fields_at(L, g.points());
  CHECK((at - B.fields()).cwiseAbs().maxCoeff() < kPointwiseTol);
  // a combination evaluated directly is the same combination of the tabulated fields
  const Eigen::VectorXd c = Eigen::VectorXd::Random(B.size());
  const Points direct = tangent_field_at(L, c, g.points());
  CHECK((direct - B.combine(c)).cwiseAbs().maxCoeff() < 100 * kPointwiseTol);
  CHECK((tangent_field_at(L, c.head(8), g.points()) - B.combine(c.head(8))).cwiseAbs().maxCoeff() < 100 * kPointwiseTol);
}

TEST_CASE("discrete Gram matrix of the tangent basis is the identity (L = 10)", "[basis]") {
  // Same quadrature error as for the harmonics: products of degree <= 2L, bound (2 L dtheta)^2/24.
  const int L = 10;
  double prev = 0;
  for (int nt : {36, 72}) {
    const sphere::Grid g(nt, 2 * nt);
    const TangentBasis B(g, L);
    const Eigen::MatrixXd G = B.gram();
    const double err = (G - Eigen::MatrixXd::Identity(G.rows(), G.cols())).cwiseAbs().maxCoeff();
    const double bound = std::pow(2 * L * g.dtheta(), 2) / 24;
    INFO("grid " << nt << " x " << 2 * nt << ": max |G - I| = " << err << " (bound " << bound << ")");
    CHECK(err < bound);
    if (nt == 72) WARN("tangent basis Gram, L=10, default grid: max |G - I| = " << err);
    if (prev > 0) CHECK(prev / err > 3.0);
    prev = err;
  }
}

TEST_CASE("analytic divergence agrees with the finite-difference divergence", "[basis]") {
  const int L = 6;
  double prev = 0;
  for (int nt : {36, 72, 144}) {
    const sphere::Grid g(nt, 2 * nt);
    const TangentBasis B(g, L);
    double worst = 0;
    for (int k = 0; k < B.size(); ++k) {
      const Eigen::VectorXd fd = sphere::divergence_fd(g, B.field(k));
      const Eigen::VectorXd an = B.divergence(k);
      // relative to the field's divergence scale sqrt(l(l+1)) * max|Y| ~ l^2
      const double scale = std::max(1.0, an.cwiseAbs().maxCoeff());
      worst = std::max(worst, (fd - an).cwiseAbs().maxCoeff() / scale);
    }
    // leading central-difference error for a degree-L field: ~ (L h)^2 / 6 per derivative
    const double bound = std::pow(L * g.dtheta(), 2) / 3;
    INFO("grid " << nt << ": max relative divergence mismatch " << worst << " (bound " << bound << ")");
    CHECK(worst < bound);
    if (prev > 0) CHECK(prev / worst > 3.0);
    prev = worst;
  }
}

TEST_CASE("project and combine are adjoint through the quadrature", "[basis]") {
  const sphere::Grid g(36, 72);
  const TangentBasis B(g, 5);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  Eigen::VectorXd c(B.size());
  for (int i = 0; i < c.size(); ++i) c[i] = nd(rng);
  const Points v = B.combine(c);
  // projecting v back gives G c
  const Eigen::VectorXd back = B.project(v);
  CHECK((back - B.gram() * c).cwiseAbs().maxCoeff() < 1e-10);
  CHECK_THROWS_AS(TangentBasis(g, 0), InvalidArgument);
}

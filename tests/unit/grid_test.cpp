// Sphere grid: quadrature, central differences with ghost rows, interpolation.
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "atlas/sphere/grid.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"
#include "test_support.h"

using namespace atlas;
using atlas::sphere::Grid;

namespace {
constexpr double kPi = std::numbers::pi;
// Weights are exact band areas; their sum telescopes to 4 pi up to round-off of ~1e4 terms.
constexpr double kWeightSumTol = 1e-12;
// Second-order schemes: halving h must shrink the error by ~4; accept >= 3 (leaves room for
// the higher-order terms at these resolutions).
constexpr double kSecondOrderRatio = 3.0;

Vec3 smooth_fn(const Vec3& s) { return Vec3(s.x() * s.x() + 0.3 * s.y(), s.x() * s.y() + s.z(), std::exp(s.z())); }

}  // namespace

TEST_CASE("grid weights are exact band areas summing to 4 pi", "[sphere]") {
  for (auto [nt, np] : {std::pair{72, 144}, {50, 100}, {7, 10}, {101, 64}}) {
    const Grid g(nt, np);
    INFO(nt << " x " << np);
    CHECK(std::abs(g.weights().sum() - 4 * kPi) < kWeightSumTol);
    CHECK(g.size() == nt * np);
    CHECK(g.theta(0) == Approx(0.5 * kPi / nt));
    CHECK(g.points().rowwise().norm().minCoeff() == Approx(1.0));
  }
  const Grid d;
  CHECK(d.n_theta() == 72);
  CHECK(d.n_phi() == 144);
  CHECK_THROWS_AS(Grid(10, 11), InvalidArgument);
  CHECK_THROWS_AS(Grid(1, 10), InvalidArgument);
  // the largest grid is atlas init's (4096 x 8192); beyond it, an error before any allocation
  CHECK_THROWS_WITH(Grid(4097, 8192), Catch::Contains("n_theta must be 2 to 4096"));
  CHECK_THROWS_WITH(Grid(100000, 200000), Catch::Contains("n_theta must be 2 to 4096"));
  CHECK_THROWS_WITH(Grid(16, 8194), Catch::Contains("n_phi must be even and 4 to 8192"));
}

TEST_CASE("quadrature of polynomials converges at second order", "[sphere]") {
  // integral of x^2 over S^2 = 4 pi / 3; of z^4 = 4 pi / 5
  double prev = 0;
  for (int nt : {18, 36, 72}) {
    const Grid g(nt, 2 * nt);
    Eigen::VectorXd u = g.points().col(0).array().square() + g.points().col(2).array().pow(4);
    const double err = std::abs(sphere::integrate(g, u) - (4 * kPi / 3 + 4 * kPi / 5));
    INFO("n_theta " << nt << " error " << err);
    if (prev > 0) CHECK(prev / err > kSecondOrderRatio);
    prev = err;
  }
  CHECK(prev < 1e-3);
}

TEST_CASE("central differences with ghost rows are second order everywhere, poles included", "[sphere]") {
  double prev_t = 0, prev_p = 0;
  for (int nt : {18, 36, 72}) {
    const Grid g(nt, 2 * nt);
    const Points f = sphere::sample(g, smooth_fn);
    const Points ft = sphere::diff_theta(g, f), fp = sphere::diff_phi(g, f);
    // exact derivatives via the chain rule: d/dtheta s = e_theta, d/dphi s = sin(theta) e_phi
    double et = 0, ep = 0;
    for (int k = 0; k < g.size(); ++k) {
      const Vec3 s = g.points().row(k);
      Eigen::Matrix3d J;  // Jacobian of smooth_fn
      J << 2 * s.x(), 0.3, 0, s.y(), s.x(), 1, 0, 0, std::exp(s.z());
      const double st = g.sin_theta()[k / g.n_phi()];
      et = std::max(et, (ft.row(k).transpose() - J * g.e_theta().row(k).transpose()).norm());
      ep = std::max(ep, (fp.row(k).transpose() - st * J * g.e_phi().row(k).transpose()).norm());
    }
    INFO("n_theta " << nt << " max error d_theta " << et << " d_phi " << ep);
    if (prev_t > 0) {
      CHECK(prev_t / et > kSecondOrderRatio);
      CHECK(prev_p / ep > kSecondOrderRatio);
    }
    prev_t = et;
    prev_p = ep;
  }
}

TEST_CASE("interpolation is exact at nodes and for constants, second order elsewhere", "[sphere]") {
  const Grid g(36, 72);
  const Points f = sphere::sample(g, smooth_fn);
  // at nodes
  const Points at_nodes = sphere::interpolate(g, f, g.points());
  CHECK(test::max_abs_diff(at_nodes, f) < 1e-12);
  // constants, including near the poles and on the seam
  Points q = test::random_unit_points(500, 3);
  q.row(0) << 0, 0, 1;
  q.row(1) << 0, 0, -1;
  q.row(2) = Vec3(1e-9, -1e-12, 1).normalized();
  q.row(3) = Vec3(1, -1e-15, 0.2).normalized();  // phi just below 2 pi
  Points c(g.size(), 3);
  c.rowwise() = Eigen::RowVector3d(1.5, -2, 0.25);
  const Points ci = sphere::interpolate(g, c, q);
  for (int i = 0; i < q.rows(); ++i) CHECK((ci.row(i) - c.row(0)).norm() < 1e-13);
  // accuracy and convergence on random points (including polar caps)
  double prev = 0;
  for (int nt : {18, 36, 72, 144}) {
    const Grid h(nt, 2 * nt);
    const Points fi = sphere::interpolate(h, sphere::sample(h, smooth_fn), q);
    double err = 0;
    for (int i = 0; i < q.rows(); ++i) err = std::max(err, (fi.row(i).transpose() - smooth_fn(q.row(i))).norm());
    INFO("n_theta " << nt << " max interpolation error " << err);
    if (prev > 0) CHECK(prev / err > kSecondOrderRatio);
    prev = err;
  }
}

TEST_CASE("the lookup's angles are to_spherical's: fields linear in theta or phi are reproduced", "[sphere]") {
  // interpolate finds a query's cell and weights from its angles (a vectorised atan2 of its own,
  // angles.cpp); bilinear weights reproduce a field linear in theta (or phi) inside the rings (or
  // columns), so the interpolated node angles must give the query's own angles. Tolerance: the
  // polynomial atan2 is within 2 ulp of std::atan2 and the weights add a few more roundings of
  // angles below 2 pi (measured 1.8e-15 rad), so 1e-14; a wrong octant or branch is off by >= 1e-3.
  const Grid g(36, 72);
  Eigen::VectorXd th(g.size()), ph(g.size());
  for (int i = 0; i < g.n_theta(); ++i)
    for (int j = 0; j < g.n_phi(); ++j) {
      th[g.index(i, j)] = g.theta(i);
      ph[g.index(i, j)] = g.phi(j);
    }
  Points q = test::random_unit_points(4000, 11);
  // the axes, both signs of each coordinate, and points next to them
  const double e = 1e-9;
  const std::vector<Vec3> special = {{1, 0, 0.3}, {-1, 0, 0.3},  {0, 1, 0.3},   {0, -1, -0.3}, {1, 1, 0.1},
                                     {-1, 1, 0},  {-1, -1, -0.5}, {1, -1, 0.7}, {1, e, 0.2},   {-1, e, 0.2},
                                     {-1, -e, 0.2}, {e, 1, -0.2}, {-e, -1, 0.2}, {0.4142, 1, 0}, {1, 0.4143, 0}};
  for (size_t k = 0; k < special.size(); ++k) q.row(static_cast<Eigen::Index>(k)) = special[k].normalized().transpose();
  const Eigen::VectorXd ti = sphere::interpolate(g, th, q), pi = sphere::interpolate(g, ph, q);
  int checked_t = 0, checked_p = 0;
  double err_t = 0, err_p = 0;
  for (int k = 0; k < q.rows(); ++k) {
    double theta, phi;
    sphere::to_spherical(q.row(k).transpose(), theta, phi);
    // between the first and last rings (beyond them the stencil takes the nodes across the pole)
    if (!(theta > g.theta(0) && theta < g.theta(g.n_theta() - 1))) continue;
    err_t = std::max(err_t, std::abs(ti[k] - theta));
    ++checked_t;
    if (phi < g.phi(g.n_phi() - 1)) {  // not in the seam's column, where phi wraps
      err_p = std::max(err_p, std::abs(pi[k] - phi));
      ++checked_p;
    }
  }
  INFO("theta: " << checked_t << " queries, max error " << err_t << "; phi: " << checked_p << ", " << err_p);
  CHECK(checked_t > 3000);
  CHECK(checked_p > 3000);
  CHECK(err_t < 1e-14);
  CHECK(err_p < 1e-14);
}

TEST_CASE("inner product and norm use the quadrature", "[sphere]") {
  const Grid g;
  const Points s = g.points();
  // <s, s> = 4 pi exactly in the quadrature (|s| = 1 at every node)
  CHECK(sphere::inner(g, s, s) == Approx(4 * kPi).epsilon(1e-13));
  CHECK(sphere::norm(g, s) == Approx(std::sqrt(4 * kPi)).epsilon(1e-13));
  CHECK_THROWS_AS(sphere::inner(g, s, Points(10, 3)), InvalidArgument);
}

TEST_CASE("divergence by finite differences of a rotation field is zero", "[sphere]") {
  const Grid g;
  // rotation about z: b = z x s is divergence-free
  Points b(g.size(), 3);
  for (int k = 0; k < g.size(); ++k) b.row(k) = Vec3::UnitZ().cross(Vec3(g.points().row(k)));
  CHECK(sphere::divergence_fd(g, b).cwiseAbs().maxCoeff() < 1e-10);
  // gradient of z: b = e_z - z s, div = -2 z
  for (int k = 0; k < g.size(); ++k) {
    const Vec3 s = g.points().row(k);
    b.row(k) = Vec3::UnitZ() - s.z() * s;
  }
  const Eigen::VectorXd div = sphere::divergence_fd(g, b);
  CHECK((div + 2 * g.points().col(2)).cwiseAbs().maxCoeff() < 2e-3);
}

TEST_CASE("coarse levels exist on every grid: nested when the sizes divide, else about size / factor", "[sphere]") {
  // divisible by 3 (n_phi / 3 even): the nested grid, as coarse_grid gives it
  for (auto [nt, np] : {std::pair{51, 102}, {72, 144}, {36, 72}, {99, 198}}) {
    const Grid g(nt, np), c = sphere::level_grid(g, 3);
    CHECK(c == sphere::coarse_grid(g, 3));
    CHECK(c.n_theta() * 3 == nt);
    CHECK(sphere::nests(g, c));
  }
  // not divisible: coarse_grid gives the grid itself, level_grid a really coarser one (with even n_phi)
  struct Case {
    int nt, np, ct, cp;
  };
  for (const Case k : {Case{50, 100, 17, 34}, Case{100, 200, 33, 66}, Case{200, 400, 67, 134}, Case{64, 128, 21, 42},
                       Case{72, 144, 14, 28}}) {
    const Grid g(k.nt, k.np);
    const int f = k.nt == 72 ? 5 : 3;  // 72 x 144 by 5: 72 does not divide by 5
    const Grid c = sphere::level_grid(g, f);
    INFO(k.nt << " x " << k.np << " by " << f << " -> " << c.n_theta() << " x " << c.n_phi());
    CHECK(sphere::coarse_grid(g, f) == g);
    CHECK(c.n_theta() == k.ct);
    CHECK(c.n_phi() == k.cp);
    CHECK(c.size() * f * f < 1.2 * g.size());
    CHECK_FALSE(sphere::nests(g, c));
  }
  // nothing to coarsen: factor 1, or fewer than 4 rings left
  CHECK(sphere::level_grid(Grid(50, 100), 1) == Grid(50, 100));
  CHECK(sphere::level_grid(Grid(10, 20), 3) == Grid(10, 20));
  CHECK(sphere::level_grid(Grid(12, 24), 3) == Grid(4, 8));
}

TEST_CASE("transfer between grids: subsampling when nested, bilinear interpolation otherwise", "[sphere]") {
  // nested: exactly the fine grid's values at the shared nodes
  const Grid fine(51, 102), coarse = sphere::level_grid(fine, 3);
  const Points f = sphere::sample(fine, smooth_fn);
  CHECK(test::max_abs_diff(sphere::transfer(fine, coarse, f), sphere::restrict_nested(fine, coarse, f)) == 0.0);
  CHECK(test::max_abs_diff(sphere::transfer(fine, fine, f), f) == 0.0);
  // not nested (50 x 100 -> 17 x 34): the interpolation error of the fine grid, O(h^2) with h = pi / 50;
  // smooth_fn has second derivatives of order 1 to 3, so |error| <= ~h^2 = 4e-3 (bilinear: h^2 / 8 per
  // direction and second derivative, summed)
  constexpr double kInterpTol = 4e-3;
  const Grid g50(50, 100), c50 = sphere::level_grid(g50, 3);
  const Points t = sphere::transfer(g50, c50, sphere::sample(g50, smooth_fn));
  const Points exact = sphere::sample(c50, smooth_fn);
  INFO("largest transfer error 50 x 100 -> 17 x 34: " << test::max_abs_diff(t, exact));
  CHECK(test::max_abs_diff(t, exact) < kInterpTol);
  CHECK_THROWS_AS(sphere::transfer(g50, c50, Points(3, 3)), InvalidArgument);
}

// The registration's slide along the cell-ratio floor (libatlas/src/registration/floor_slide.h):
// the cells near the floor are min_jacobian's own triangles and ratios, their first-order model
// agrees with finite differences of the ratios under the registration's step G o exp(eps v), and
// the nearest direction that keeps them from shrinking satisfies the optimality conditions of
// that projection. The registration that uses them is tested in register_surfaces_test.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "atlas/basis/tangent_basis.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/sphere_map.h"
#include "planted.h"
#include "test_support.h"
// white box: the registration's internal helpers
#include "../../libatlas/src/registration/floor_slide.h"

using namespace atlas;
using atlas::registration::detail::FloorCell;
using atlas::sphere::Grid;

namespace {

// a smooth warp of the sphere: the time-1 flow of a random degree-4 field of the given size
Points smooth_warp(const Grid& g, double amplitude, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd;
  Eigen::VectorXd c(basis::tangent_basis_size(4));
  for (Eigen::Index i = 0; i < c.size(); ++i) c[i] = nd(rng);
  c *= amplitude / c.norm();
  return test::flow(g.points(), c, 4);
}

double triple(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); }

// a cell's signed volume under G (min_jacobian's: a pole's image is its ring's normalised sum)
double raw_ratio(const Grid& g, const FloorCell& c, const Points& G) {
  Vec3 A;
  if (c.node[0] >= 0) {
    A = G.row(c.node[0]);
  } else {
    const int first = c.node[0] == -1 ? 0 : (g.n_theta() - 1) * g.n_phi();
    A = G.middleRows(first, g.n_phi()).colwise().sum().transpose().normalized();
  }
  return triple(A, G.row(c.node[1]), G.row(c.node[2]));
}

}  // namespace

TEST_CASE("the cells below a band are min_jacobian's triangles and ratios", "[registration]") {
  for (const Grid& g : {Grid(24, 48), Grid(7, 12), Grid(2, 4)}) {
    const Points G = smooth_warp(g, 0.8, 3);
    const int all = 2 * g.n_phi() * (g.n_theta() - 1) + 2 * g.n_phi();
    const auto cells = registration::detail::cells_below(g, G, std::numeric_limits<double>::infinity(), 1 << 30);
    INFO("grid " << g.n_theta() << " x " << g.n_phi());
    REQUIRE(static_cast<int>(cells.size()) == all);
    CHECK(cells.front().ratio == sphere::min_jacobian(g, G));  // the same rounding: == on purpose
    bool sorted = true;
    for (size_t k = 1; k < cells.size(); ++k) sorted = sorted && cells[k - 1].ratio <= cells[k].ratio;
    CHECK(sorted);
    // a band and a cap: exactly the cells below it, the smallest ones
    const double band = cells[cells.size() / 3].ratio;
    const auto below = registration::detail::cells_below(g, G, band, 1 << 30);
    CHECK(below.size() == static_cast<size_t>(std::count_if(cells.begin(), cells.end(), [&](const FloorCell& c) { return c.ratio < band; })));
    const auto few = registration::detail::cells_below(g, G, band, 5);
    REQUIRE(few.size() == std::min<size_t>(5, below.size()));
    for (size_t k = 0; k < few.size(); ++k) CHECK(few[k].ratio == cells[k].ratio);
    // the derivative with respect to each node's image is that of the triple product
    const FloorCell& c = cells[all / 2];
    if (c.node[0] >= 0) {
      const double ref = raw_ratio(g, c, G) / c.ratio;
      for (int v = 0; v < 3; ++v)
        for (int d = 0; d < 3; ++d) {
          Points Gp = G, Gm = G;
          Gp(c.node[v], d) += 1e-6;
          Gm(c.node[v], d) -= 1e-6;
          const double fd = (raw_ratio(g, c, Gp) - raw_ratio(g, c, Gm)) / ref / 2e-6;
          // the triple product is linear in each node: central differences are exact to round-off
          CHECK(std::abs(fd - c.d_ratio[v][d]) <= 1e-7 * (1 + std::abs(fd)));
        }
    }
    // a fan cell moves with every node of its ring through the pole's image (the ring's
    // normalised sum): d_pole, against central differences (O(1e-12) of a smooth function)
    for (int pole : {-1, -2}) {
      const auto fan = std::find_if(cells.begin(), cells.end(), [&](const FloorCell& x) { return x.node[0] == pole; });
      REQUIRE(fan != cells.end());
      const double ref = raw_ratio(g, *fan, G) / fan->ratio;
      const int first = pole == -1 ? 0 : (g.n_theta() - 1) * g.n_phi();
      for (int j : {0, g.n_phi() / 2 + 1}) {
        const int k = first + j;
        if (k == fan->node[1] || k == fan->node[2]) continue;
        for (int d = 0; d < 3; ++d) {
          Points Gp = G, Gm = G;
          Gp(k, d) += 1e-6;
          Gm(k, d) -= 1e-6;
          const double fd = (raw_ratio(g, *fan, Gp) - raw_ratio(g, *fan, Gm)) / ref / 2e-6;
          CHECK(std::abs(fd - fan->d_pole[d]) <= 1e-6 * (1 + std::abs(fd)));
        }
      }
    }
  }
}

TEST_CASE("the floor cells' ratio gradients agree with finite differences of the step", "[registration]") {
  // The model differentiates the bilinear look-up of G by central differences a quarter of a cell
  // along e_theta and e_phi: the mean of the two one-sided slopes across the grid lines through a
  // node. Against the symmetric difference of the step (+eps and -eps, which averages the same
  // way) it is right to O(h^2): measured worst relative errors TWO_24 (24 x 48) and TWO_48
  // (48 x 96). A step in one direction sees one side's slope, which differs by O(h |G''|): measured
  // ONE_24 and ONE_48. The bounds (1e-2 and a halving for the symmetric difference, a fall by a
  // quarter for the one-sided one) leave room for other seeds, while an error in the chain rule (a
  // frame component, a missing node, a sign, a fan cell's ring) is O(1).
  std::vector<double> two, one;
  for (const Grid& g : {Grid(24, 48), Grid(48, 96)}) {
    const Points G = smooth_warp(g, 0.8, 5);
    const int L = 6;
    std::mt19937_64 rng(9);
    std::normal_distribution<double> nd;
    // the 12 smallest inner cells (compressed by the warp), 12 of the others and 8 fan cells
    auto all = registration::detail::cells_below(g, G, std::numeric_limits<double>::infinity(), 1 << 30);
    std::vector<FloorCell> cells;
    for (const FloorCell& c : all)
      if (c.node[0] >= 0 && cells.size() < 12) cells.push_back(c);
    for (size_t k = all.size() / 2; k < all.size() && cells.size() < 24; k += 37)
      if (all[k].node[0] >= 0) cells.push_back(all[k]);
    int north = 0, south = 0;
    for (const FloorCell& c : all)
      if ((c.node[0] == -1 && north++ < 4) || (c.node[0] == -2 && south++ < 4)) cells.push_back(c);
    REQUIRE(cells.size() == 32);
    const std::vector<int> pinned = {cells[3].node[1], 5};  // held nodes (landmarks) do not move; 5 is on the north ring
    auto image = [&](const Points& p) { return sphere::normalised_rows(sphere::interpolate(g, G, p)); };
    const auto grads = registration::detail::ratio_gradients(g, L, cells, image, pinned);
    REQUIRE(grads.size() == cells.size());
    double w2 = 0, w1 = 0;
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXd x(basis::tangent_basis_size(L));
      for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = nd(rng);
      Points v = basis::tangent_field_at(L, x, g.points());
      for (int k : pinned) v.row(k).setZero();
      const double eps = 1e-6;
      const Points Gp = sphere::compose_exp(g, G, v, eps), Gm = sphere::compose_exp(g, G, v, -eps);
      for (size_t c = 0; c < cells.size(); ++c) {
        const double ref = raw_ratio(g, cells[c], G) / cells[c].ratio;
        const double r0 = raw_ratio(g, cells[c], G) / ref, rp = raw_ratio(g, cells[c], Gp) / ref, rm = raw_ratio(g, cells[c], Gm) / ref;
        // relative to the size of the ratio's sensitivity to this step (|grad| |x| would hide
        // errors: most of x's fields barely move a cell's nodes)
        double scale = 0;
        for (int k = 0; k < 3; ++k)
          if (cells[c].node[k] >= 0) scale += cells[c].d_ratio[k].norm() * v.row(cells[c].node[k]).norm();
        if (cells[c].node[0] < 0) {
          const int first = cells[c].node[0] == -1 ? 0 : (g.n_theta() - 1) * g.n_phi();
          for (int j = 0; j < g.n_phi(); ++j) scale += cells[c].d_pole.norm() * v.row(first + j).norm();
        }
        const double model = grads[c].dot(x);
        w2 = std::max(w2, std::abs((rp - rm) / (2 * eps) - model) / scale);
        w1 = std::max(w1, std::abs((rp - r0) / eps - model) / scale);
      }
    }
    two.push_back(w2);
    one.push_back(w1);
  }
  INFO("worst relative error, symmetric difference: 24 x 48 " << two[0] << ", 48 x 96 " << two[1] << "; one-sided: " << one[0]
                                                               << ", " << one[1]);
  WARN("floor model vs finite differences: symmetric " << two[0] << " / " << two[1] << ", one-sided " << one[0] << " / " << one[1]);
  CHECK(two[0] < 1e-2);
  CHECK(two[1] < two[0] / 2);
  CHECK(one[1] < one[0] * 0.75);
}

TEST_CASE("the nearest direction in the cone of the floor cells satisfies the projection's optimality conditions", "[registration]") {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> nd;
  auto random = [&](int n) {
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = nd(rng);
    return x;
  };
  SECTION("orthogonal constraints: the violated components are removed exactly") {
    Eigen::VectorXd p(4);
    p << -1.0, 2.0, -3.0, 4.0;
    const std::vector<Eigen::VectorXd> C = {Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector4d(0, 2, 0, 0), Eigen::Vector4d(0, 0, 3, 0)};
    const Eigen::VectorXd d = registration::detail::nearest_in_cone(p, C);
    CHECK(d == Eigen::Vector4d(0, 2, 0, 4));
  }
  SECTION("random cones: feasible, stationary, complementary") {
    // KKT conditions of min |d - p|^2 s.t. c.d >= 0: d - p = sum lambda_c c with lambda >= 0,
    // c.d >= 0, lambda_c (c.d) = 0. lambda is recovered by least squares on the active rows;
    // tolerances 1e-9 relative (Hildreth's sweeps stop at 1e-12 |p| of movement)
    for (int trial = 0; trial < 20; ++trial) {
      const int n = 12, m = 1 + trial % 8;
      const Eigen::VectorXd p = random(n);
      std::vector<Eigen::VectorXd> C;
      for (int c = 0; c < m; ++c) C.push_back(random(n));
      C.push_back(Eigen::VectorXd::Zero(n));  // ignored
      const Eigen::VectorXd d = registration::detail::nearest_in_cone(p, C);
      for (const auto& c : C) CHECK(c.dot(d) >= -1e-9 * p.norm() * std::max(c.norm(), 1.0));
      std::vector<int> active;
      for (int c = 0; c < m; ++c)
        if (std::abs(C[c].dot(d)) <= 1e-9 * p.norm() * C[c].norm()) active.push_back(c);
      Eigen::MatrixXd A(n, static_cast<Eigen::Index>(active.size()));
      for (size_t k = 0; k < active.size(); ++k) A.col(static_cast<Eigen::Index>(k)) = C[active[k]];
      const Eigen::VectorXd r = d - p;
      if (active.empty()) {
        CHECK(r.norm() <= 1e-12 * p.norm());
        continue;
      }
      const Eigen::VectorXd lambda = A.colPivHouseholderQr().solve(r);
      INFO("trial " << trial << ": " << active.size() << " active of " << m);
      CHECK((A * lambda - r).norm() <= 1e-8 * p.norm());
      CHECK(lambda.minCoeff() >= -1e-8 * p.norm());
    }
  }
}

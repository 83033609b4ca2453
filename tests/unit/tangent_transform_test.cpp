// The separable transform computes the same projections and syntheses as the dense basis.
#include <random>

#include "atlas/basis/tangent_basis.h"
#include "atlas/basis/tangent_transform.h"
#include "atlas/sphere/grid_ops.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::basis;

// Two summation orders of the same finite sums: agreement to ~1e-12 relative is round-off.
constexpr double kRoundOff = 1e-11;

TEST_CASE("separable analysis equals the dense projection, with the divergence term", "[basis]") {
  const sphere::Grid g(36, 72);
  const int L = 8;
  const TangentBasis B(g, L);
  const TangentTransform T(g, L);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> nd;
  Points u(g.size(), 3);
  Eigen::VectorXd h(g.size());
  for (int k = 0; k < g.size(); ++k) {
    const Vec3 s = g.points().row(k);
    Vec3 x(nd(rng), nd(rng), nd(rng));
    u.row(k) = x - x.dot(s) * s;  // tangent
    h[k] = nd(rng);
  }
  Eigen::VectorXd ut(g.size()), up(g.size());
  for (int k = 0; k < g.size(); ++k) {
    ut[k] = u.row(k).dot(g.e_theta().row(k));
    up[k] = u.row(k).dot(g.e_phi().row(k));
  }
  // dense: <u, b_k> + sum w h div b_k
  Eigen::VectorXd dense = B.project(u);
  dense += B.divergences().transpose() * g.weights().cwiseProduct(h);
  for (int l : {3, 6, 8}) {
    const Eigen::VectorXd fast = T.analyse(ut, up, &h, l);
    REQUIRE(fast.size() == tangent_basis_size(l));
    const double err = (fast - dense.head(fast.size())).cwiseAbs().maxCoeff() / dense.cwiseAbs().maxCoeff();
    INFO("L " << l << " relative mismatch " << err);
    CHECK(err < kRoundOff);
  }
  const Eigen::VectorXd no_h = T.analyse(ut, up, nullptr, L);
  CHECK((no_h - B.project(u)).cwiseAbs().maxCoeff() < kRoundOff * B.project(u).cwiseAbs().maxCoeff());
}

TEST_CASE("separable synthesis equals the dense combination", "[basis]") {
  const sphere::Grid g(36, 72);
  const int L = 7;
  const TangentBasis B(g, L);
  const TangentTransform T(g, 10);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> nd;
  Eigen::VectorXd a(tangent_basis_size(L));
  for (int i = 0; i < a.size(); ++i) a[i] = nd(rng);
  const Points dense = B.combine(a);
  Eigen::VectorXd vt, vp;
  T.synthesise(a, L, vt, vp);
  double err = 0;
  for (int k = 0; k < g.size(); ++k) {
    const Vec3 v = vt[k] * g.e_theta().row(k) + vp[k] * g.e_phi().row(k);
    err = std::max(err, (v.transpose() - dense.row(k)).norm());
  }
  CHECK(err < kRoundOff * dense.cwiseAbs().maxCoeff());
}

// dQ and its adjoint: the dot-product test to 1e-10, and dQ against finite differences of Q.
#include <random>

#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

namespace {
double max_abs_diff_points(const Points& a, const Points& b) { return (a - b).cwiseAbs().maxCoeff(); }
}  // namespace

TEST_CASE("adjoint of dQ passes the dot-product test to 1e-10", "[qmap]") {
  const sphere::Grid g(36, 72);
  for (const auto& shape : {synth::creature(), synth::star_shape({5, 0.2, 4})}) {
    const Points f = qmap::normalise(g, synth::sample_grid(g, shape));
    for (unsigned seed : {1u, 2u, 3u}) {
      const Points df = test::random_vectors(g.size(), seed), u = test::random_vectors(g.size(), seed + 10);
      const double lhs = sphere::inner(g, u, qmap::dq(g, f, df));
      const double rhs = sphere::inner(g, qmap::dq_adjoint(g, f, u), df);
      INFO(shape.name << " seed " << seed << ": " << lhs << " vs " << rhs);
      CHECK(std::abs(lhs - rhs) <= 1e-10 * std::max(std::abs(lhs), std::abs(rhs)));
    }
  }
}

TEST_CASE("dQ agrees with central differences of Q", "[qmap]") {
  // Q is smooth away from |a| = 0, so central differences converge at O(eps^2): the mismatch must
  // fall ~100x per 10x smaller eps (>= 30x accepted) and be small at eps = 1e-5. A random
  // (rough) df has large finite-difference derivatives, hence the sizeable eps^2 term.
  const sphere::Grid g(36, 72);
  const Points f = qmap::normalise(g, synth::sample_grid(g, synth::creature()));
  const Points df = test::random_vectors(g.size(), 7);
  const Points an = qmap::dq(g, f, df);
  double prev = 0;
  for (double eps : {1e-3, 1e-4, 1e-5}) {
    const Points fd = (qmap::q_map(g, f + eps * df) - qmap::q_map(g, f - eps * df)) / (2 * eps);
    const double rel = sphere::norm(g, fd - an) / sphere::norm(g, an);
    INFO("eps " << eps << ": relative mismatch " << rel);
    if (prev > 0) CHECK(prev / rel > 30);
    prev = rel;
  }
  CHECK(prev < 1e-3);
}

TEST_CASE("d|a| agrees with central differences and its adjoint passes the dot-product test", "[qmap]") {
  // d|a| is the derivative of a smooth function of the central differences: the finite-difference
  // mismatch falls as eps^2 (>= 30x per decade accepted, as for dQ); the adjoint is exact in the
  // weighted inner product, so the two sides agree to round-off (1e-10 relative).
  const sphere::Grid g(36, 72);
  const Points f = qmap::normalise(g, synth::sample_grid(g, synth::star_shape({5, 0.2, 9})));
  const qmap::QDerivative D(g, f);
  const Points df = test::random_vectors(g.size(), 21);
  const Eigen::VectorXd an = D.area_factor_derivative(df);
  double prev = 0;
  for (double eps : {1e-3, 1e-4, 1e-5}) {
    const Eigen::VectorXd fd = (qmap::area_factor(g, f + eps * df) - qmap::area_factor(g, f - eps * df)) / (2 * eps);
    const double rel = (fd - an).cwiseProduct(g.weights().cwiseSqrt()).norm() / an.cwiseProduct(g.weights().cwiseSqrt()).norm();
    INFO("eps " << eps << ": relative mismatch " << rel);
    if (prev > 0) CHECK(prev / rel > 30);
    prev = rel;
  }
  CHECK(prev < 1e-4);
  Eigen::VectorXd rho = Eigen::VectorXd::Random(g.size());
  const double lhs = sphere::integrate(g, rho.cwiseProduct(an));
  const double rhs = sphere::inner(g, D.area_factor_adjoint(rho), df);
  CHECK(std::abs(lhs - rhs) <= 1e-10 * std::abs(lhs));
  // the area gradient is the adjoint applied to 1: dA[df] = <grad A, df>; on the unit-area surface
  // scaling by (1 + t) changes the area by (1 + t)^2, so <grad A, f> = 2 exactly (up to round-off)
  const Points grad_area = D.area_factor_adjoint(Eigen::VectorXd::Ones(g.size()));
  CHECK(sphere::inner(g, grad_area, f) == Approx(2.0 * qmap::surface_area(g, f)).epsilon(1e-10));
  // the class and the free functions give the same numbers
  CHECK(max_abs_diff_points(D.apply(df), qmap::dq(g, f, df)) == 0.0);
}

TEST_CASE("the derivative of Q o normalise agrees with central differences, its adjoint with the dot-product test",
          "[qmap]") {
  // Q o normalise is smooth away from |a| = 0: central differences converge at O(eps^2) (>= 30x
  // per decade, as for dQ); the adjoint is exact in the weighted product (1e-10 relative).
  // P h = normalise_derivative(h) is the same derivative before Q: checked the same way.
  const sphere::Grid g(36, 72);
  for (const auto& shape : {synth::creature(), synth::star_shape({5, 0.2, 4})}) {
    const Points f = qmap::normalise(g, synth::sample_grid(g, shape));
    const qmap::QDerivative D(g, f);
    const Points h = test::random_vectors(g.size(), 31), u = test::random_vectors(g.size(), 32);
    const Points an = D.apply_normalised(h), pn = D.normalise_derivative(h);
    // dQ[P h] by its two routes
    CHECK(sphere::norm(g, an - D.apply(pn)) <= 1e-10 * sphere::norm(g, an));
    double prev = 0, prev_p = 0;
    for (double eps : {1e-3, 1e-4, 1e-5}) {
      const Points fd = (qmap::q_map(g, qmap::normalise(g, f + eps * h)) - qmap::q_map(g, qmap::normalise(g, f - eps * h))) / (2 * eps);
      const Points fp = (qmap::normalise(g, f + eps * h) - qmap::normalise(g, f - eps * h)) / (2 * eps);
      const double rel = sphere::norm(g, fd - an) / sphere::norm(g, an), rel_p = sphere::norm(g, fp - pn) / sphere::norm(g, pn);
      INFO(shape.name << " eps " << eps << ": relative mismatch " << rel << ", of P: " << rel_p);
      if (prev > 0) CHECK(prev / rel > 30);
      if (prev_p > 0) CHECK(prev_p / rel_p > 30);
      prev = rel;
      prev_p = rel_p;
    }
    CHECK(prev < 1e-3);
    const double lhs = sphere::inner(g, u, an), rhs = sphere::inner(g, D.adjoint_normalised(u), h);
    CHECK(std::abs(lhs - rhs) <= 1e-10 * std::max(std::abs(lhs), std::abs(rhs)));
    // P kills translations and f itself (to round-off of the O(1) sums)
    Points shift = Points::Zero(g.size(), 3);
    shift.col(1).setConstant(0.3);
    CHECK(sphere::norm(g, D.normalise_derivative(shift)) < 1e-12);
    CHECK(sphere::norm(g, D.normalise_derivative(f)) < 1e-12);
  }
}

// dQ and its adjoint: the dot-product test to 1e-10, and dQ against finite differences of Q.
#include <random>

#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

namespace {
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

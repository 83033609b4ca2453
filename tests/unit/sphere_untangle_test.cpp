// Untangling a spherical triangulation (param/sphere_untangle.h): the energy's gradient against
// finite differences; a tangle planted by a large landmark flow on a coarse icosphere (the flow is
// a diffeomorphism, the straight-edged faces tip over) is untangled with the held vertices kept
// bit for bit; a valid layout is returned untouched; a bad reference is refused.
#include <cmath>
#include <random>

#include "atlas/core/error.h"
#include "atlas/param/sphere_untangle.h"
#include "atlas/sphere/landmark_flow.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;

namespace {
int flipped(const Faces& F, const Points& U) {
  int n = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = U.row(F(f, 0)), b = U.row(F(f, 1)), c = U.row(F(f, 2));
    if (!(a.dot(b.cross(c)) > 0)) ++n;
  }
  return n;
}
}  // namespace

TEST_CASE("untangle energy: gradient against central differences", "[param][untangle]") {
  const mesh::TriMesh m = synth::icosphere(2);  // 162 vertices
  const Points ref = m.V.rowwise().normalized();
  // a tangled layout: every vertex pushed by up to 0.15 rad, which tips some faces over
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  Points U = ref;
  for (Eigen::Index v = 0; v < U.rows(); ++v) U.row(v) = (U.row(v) + Eigen::RowVector3d(u(rng), u(rng), u(rng))).normalized();
  REQUIRE(flipped(m.F, U) > 0);  // the check covers tipped-over faces, where chi is smallest
  for (auto shapes : {param::UntangleOptions::Shapes::Uniform, param::UntangleOptions::Shapes::Layout}) {
    param::UntangleOptions o;
    o.shapes = shapes;
    for (double eps : {1.0, 0.05}) {
      Points G;
      param::untangle_energy(m.F, U, ref, eps, o, &G);
      // central differences with h = 1e-6: truncation ~h^2 |E'''| and round-off ~1e-16 |E| / h
      // both well below 1e-6 of the gradient's scale
      const double h = 1e-6, scale = G.cwiseAbs().maxCoeff();
      double worst = 0;
      for (int v : {0, 17, 55, 120, 161})
        for (int k = 0; k < 3; ++k) {
          Points P = U, M = U;
          P(v, k) += h;
          M(v, k) -= h;
          const double fd = (param::untangle_energy(m.F, P, ref, eps, o) - param::untangle_energy(m.F, M, ref, eps, o)) / (2 * h);
          worst = std::max(worst, std::abs(fd - G(v, k)));
        }
      INFO("eps " << eps << ": largest difference " << worst << " against gradient scale " << scale);
      CHECK(worst < 1e-6 * scale);
    }
  }
}

TEST_CASE("untangle energy: the vectorised face terms give the scalar formula to the last bit", "[param][untangle]") {
  // the energy is computed a block of 64 faces at a time in vectorised loops (untangle_terms.cpp)
  // that promise the scalar formula's values operation for operation, so that a change of the
  // kernel changes no result; the formula here is the scalar code it replaced (Eigen's 3-vector
  // dot products sum (x + y) + z), on 80 faces (a partial block) and 320
  for (int level : {1, 2}) {
    const mesh::TriMesh m = synth::icosphere(level);
    const Points ref = m.V.rowwise().normalized();
    std::mt19937 rng(11);
    const double push = level == 1 ? 0.7 : 0.3;  // enough to tip faces over (negative D)
    std::uniform_real_distribution<double> u(-push, push);
    Points U = ref;
    for (Eigen::Index v = 0; v < U.rows(); ++v) U.row(v) = (U.row(v) + Eigen::RowVector3d(u(rng), u(rng), u(rng))).normalized();
    REQUIRE(flipped(m.F, U) > 0);
    const double theta = 0.5, eps = 0.05;
    // Shapes::Uniform: every reference face an equilateral triangle of area 4 pi / #F
    const double A = 4 * std::acos(-1.0) / static_cast<double>(m.F.rows()), l2 = 4 * A / std::sqrt(3.0);
    const double q11 = l2, q12 = 0.5 * l2, q22 = l2, det = 2 * A, s = 1.0 / (4 * A * A);
    double e = 0;
    Points g = Points::Zero(U.rows(), 3);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const Vec3 a = U.row(m.F(f, 0)), b = U.row(m.F(f, 1)), c = U.row(m.F(f, 2));
      const Vec3 e1 = b - a, e2 = c - a, bc = b.cross(c);
      const double T = (e1.squaredNorm() * q22 - 2 * e1.dot(e2) * q12 + e2.squaredNorm() * q11) * s;
      const double D = a.dot(bc) / det, root = std::sqrt(eps * eps + D * D), X = 0.5 * (D + root);
      const double num = (1 - theta) * T + theta * (D * D + 1);
      e += A * num / X;
      const double dE_dT = A * (1 - theta) / X, dE_dD = A * (theta * 2 * D / X - num / (X * X) * (X / root));
      const Vec3 t1 = 2 * s * (q22 * e1 - q12 * e2), t2 = 2 * s * (q11 * e2 - q12 * e1);
      g.row(m.F(f, 0)) += (dE_dT * (-t1 - t2) + dE_dD / det * bc).transpose();
      g.row(m.F(f, 1)) += (dE_dT * t1 + dE_dD / det * c.cross(a)).transpose();
      g.row(m.F(f, 2)) += (dE_dT * t2 + dE_dD / det * a.cross(b)).transpose();
    }
    Points G;
    const double E = param::untangle_energy(m.F, U, ref, eps, {}, &G);
    INFO(m.F.rows() << " faces: energy " << E << " against " << e);
    CHECK(E == e);
    CHECK(test::max_abs_diff(G, g) == 0);
  }
}

TEST_CASE("untangling a tangle planted by a large landmark flow", "[param][untangle]") {
  const mesh::TriMesh m = synth::icosphere(3);  // 642 vertices, faces about 9 degrees across
  const Points ref = m.V.rowwise().normalized();
  // six vertices sent to each other's places (a 6-cycle) by the flow: the continuous map is one to
  // one, but it turns and squeezes whole caps, which straight-edged faces cannot follow
  const std::vector<int> held = {0, 100, 200, 300, 400, 500};
  Points from(6, 3), to(6, 3);
  for (int k = 0; k < 6; ++k) from.row(k) = ref.row(held[static_cast<size_t>(k)]);
  for (int k = 0; k < 6; ++k) to.row(k) = from.row((k + 1) % 6);
  Points U = sphere::landmark_flow(ref, from, to);
  for (int k = 0; k < 6; ++k) U.row(held[static_cast<size_t>(k)]) = to.row(k);
  const int before = flipped(m.F, U);
  INFO("faces tipped over by the flow: " << before);
  REQUIRE(before > 0);  // otherwise the test would not test anything
  const Points moved = U;
  for (auto shapes : {param::UntangleOptions::Shapes::Uniform, param::UntangleOptions::Shapes::Layout}) {
    Points V = moved;
    param::UntangleOptions o;
    o.shapes = shapes;
    const auto st = param::untangle_on_sphere(m.F, V, held, ref, o);
    INFO("shapes " << static_cast<int>(shapes) << ": " << st.flipped_before << " -> " << st.flipped_after << " in "
                   << st.iterations << " iterations, " << st.outer << " rounds, " << st.moved << " vertices moved");
    CHECK(st.flipped_before == before);
    CHECK(st.flipped_after == 0);
    CHECK(flipped(m.F, V) == 0);
    CHECK(st.min_ratio > 0);
    for (int k = 0; k < 6; ++k) CHECK((V.row(held[static_cast<size_t>(k)]) - to.row(k)).cwiseAbs().maxCoeff() == 0.0);
    CHECK((V.rowwise().norm().array() - 1).abs().maxCoeff() < 1e-12);  // on the sphere to round-off
  }
}

TEST_CASE("untangling: a valid layout is returned as it is, and bad input is refused", "[param][untangle]") {
  const mesh::TriMesh m = synth::icosphere(2);
  const Points ref = m.V.rowwise().normalized();
  Points U = ref;
  const auto st = param::untangle_on_sphere(m.F, U, {0}, ref);
  CHECK(st.flipped_before == 0);
  CHECK(st.iterations == 0);
  CHECK((U - ref).cwiseAbs().maxCoeff() == 0.0);
  Points bad = ref;
  bad.row(m.F(0, 0)).swap(bad.row(m.F(0, 1)));  // the reference itself tangled
  CHECK_THROWS_AS(param::untangle_on_sphere(m.F, U, {}, bad), InvalidArgument);
  CHECK_THROWS_AS(param::untangle_on_sphere(m.F, U, {100000}, ref), InvalidArgument);
  CHECK_THROWS_AS(param::untangle_on_sphere(m.F, U, {}, ref.topRows(10)), InvalidArgument);
}

// The relaxation after untangling runs on a level of the progressive mesh, whose layout matrix also
// holds rows of vertices not yet inserted (zero rows): those are neither moved nor read, and the
// level's vertices do move (a first version made every row free, and the zero rows' NaN gradient
// stopped it before its first step).
TEST_CASE("relaxation towards the surface: rows outside the faces are left alone", "[param][untangle]") {
  const mesh::TriMesh m = synth::icosphere(2);
  // the surface: the sphere stretched into an ellipsoid, so the spherical layout is not its optimum
  Points surface = m.V;
  surface.col(0) *= 2.0;
  Points U(m.V.rows() + 5, 3);
  U.topRows(m.V.rows()) = m.V.rowwise().normalized();
  U.bottomRows(5).setZero();
  Points S(U.rows(), 3);
  S.topRows(m.V.rows()) = surface;
  S.bottomRows(5).setZero();
  const Points before = U;
  const auto st = param::relax_towards_surface(m.F, U, {0, 40}, S, 200);
  INFO("iterations " << st.iterations << ", energy " << st.energy_before << " -> " << st.energy_after);
  CHECK(st.iterations > 0);
  CHECK(st.energy_after < st.energy_before);
  CHECK(flipped(m.F, U) == 0);  // the line search keeps every face positive
  CHECK((U.bottomRows(5).array() == 0.0).all());
  CHECK((U.row(0) - before.row(0)).cwiseAbs().maxCoeff() == 0.0);
  CHECK((U.row(40) - before.row(40)).cwiseAbs().maxCoeff() == 0.0);
  CHECK(U.allFinite());
}

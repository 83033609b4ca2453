// The hot loops of a shape distance (central differences, area factor, bilinear look-up, cell
// ratios, the harmonic transforms' ring sums) run through fast paths: flat loops over a ring's
// contiguous numbers, precomputed reference volumes, kernels compiled with a vectorised AVX2 clone
// (no FMA). Each must give the plain per-node formula's numbers bit for bit, on whichever clone
// this CPU selects: a registration is a local descent, and a change in the last bit of a cell
// ratio or an energy sends some pairs to another local minimum (docs/geodesics.md). So every
// comparison here is exact (==), against the plain formula written out node by node, on grids
// whose rings are shorter than a vector block, odd, or all next to a pole.
#include <cmath>
#include <random>
#include <vector>

#include "atlas/basis/real_sh.h"
#include "atlas/basis/tangent_transform.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/sphere_map.h"
#include "test_support.h"
// white box: the look-up's own angles (within 2 ulp of std::atan2's), so that the plain stencil
// below starts from the same grid coordinates
#include "../../libatlas/src/sphere/angles.h"

using namespace atlas;
using atlas::sphere::Grid;

namespace {

// the grids: the default, rings shorter than one 16-node block (10 columns), an odd number of
// rings (7), two rings only (both next to a pole), one inner ring of 4 nodes (its kernel gets
// 2), and rings of 2 blocks and 2 nodes (34)
std::vector<Grid> kernel_grids() {
  return {Grid(), Grid(6, 10), Grid(7, 12), Grid(2, 4), Grid(3, 4), Grid(9, 34)};
}

// a bumpy surface: the unit sphere scaled by a random radius per node (not smooth: every
// neighbour difference matters)
Points random_surface(const Grid& g, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> r(0.7, 1.3);
  Points f(g.size(), 3);
  for (int k = 0; k < g.size(); ++k) f.row(k) = g.points().row(k) * r(rng);
  return f;
}

int up_node(const Grid& g, int i, int j) { return i > 0 ? g.index(i - 1, j) : g.index(0, g.across_pole(j)); }
int dn_node(const Grid& g, int i, int j) {
  return i < g.n_theta() - 1 ? g.index(i + 1, j) : g.index(g.n_theta() - 1, g.across_pole(j));
}

Points plain_diff_theta(const Grid& g, const Points& f) {
  const double s = 1.0 / (2.0 * g.dtheta());
  Points out(g.size(), 3);
  for (int i = 0; i < g.n_theta(); ++i)
    for (int j = 0; j < g.n_phi(); ++j) out.row(g.index(i, j)) = (f.row(dn_node(g, i, j)) - f.row(up_node(g, i, j))) * s;
  return out;
}

Points plain_diff_phi(const Grid& g, const Points& f) {
  const double s = 1.0 / (2.0 * g.dphi());
  Points out(g.size(), 3);
  for (int i = 0; i < g.n_theta(); ++i)
    for (int j = 0; j < g.n_phi(); ++j)
      out.row(g.index(i, j)) = (f.row(g.index(i, g.next_column(j))) - f.row(g.index(i, g.prev_column(j)))) * s;
  return out;
}

Eigen::VectorXd plain_area_factor(const Grid& g, const Points& f) {
  const Points ft = plain_diff_theta(g, f), fp = plain_diff_phi(g, f);
  Eigen::VectorXd af(g.size());
  for (int i = 0; i < g.n_theta(); ++i)
    for (int j = 0; j < g.n_phi(); ++j) {
      const int k = g.index(i, j);
      af[k] = (Vec3(ft.row(k)).cross(Vec3(fp.row(k))) * (1.0 / g.sin_theta()[i])).norm();
    }
  return af;
}

Points plain_interpolate(const Grid& g, const Points& f, const Points& q) {
  const int nt = g.n_theta(), np = g.n_phi();
  Points out(q.rows(), 3);
  double t[1], u[1];
  for (Eigen::Index p = 0; p < q.rows(); ++p) {
    sphere::detail::grid_coordinates(q.row(p).data(), 1, g.dtheta(), g.dphi(), t, u);
    const int i0 = std::clamp(static_cast<int>(std::floor(t[0])), -1, nt - 1);
    const double a = std::clamp(t[0] - i0, 0.0, 1.0);
    int j0 = static_cast<int>(std::floor(u[0]));
    const double b = std::clamp(u[0] - j0, 0.0, 1.0);
    j0 = ((j0 % np) + np) % np;
    const int j1 = (j0 + 1) % np;
    auto node = [&](int i, int j) {
      if (i < 0) return g.index(0, g.across_pole(j));
      if (i >= nt) return g.index(nt - 1, g.across_pole(j));
      return g.index(i, j);
    };
    out.row(p) = (1 - a) * (1 - b) * f.row(node(i0, j0)) + (1 - a) * b * f.row(node(i0, j1)) +
                 a * (1 - b) * f.row(node(i0 + 1, j0)) + a * b * f.row(node(i0 + 1, j1));
  }
  return out;
}

double plain_min_jacobian(const Grid& g, const Points& G) {
  const int nt = g.n_theta(), np = g.n_phi();
  const Points& S = g.points();
  const Vec3 north = G.topRows(np).colwise().sum().normalized(), south = G.bottomRows(np).colwise().sum().normalized();
  auto ratio = [](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& A, const Vec3& B, const Vec3& C) {
    return A.dot(B.cross(C)) / a.dot(b.cross(c));
  };
  double worst = std::numeric_limits<double>::infinity();
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int jn = g.next_column(j);
      if (i + 1 < nt) {
        const int a = g.index(i, j), b = g.index(i, jn), c = g.index(i + 1, j), d = g.index(i + 1, jn);
        worst = std::min(worst, ratio(S.row(a), S.row(c), S.row(d), G.row(a), G.row(c), G.row(d)));
        worst = std::min(worst, ratio(S.row(a), S.row(d), S.row(b), G.row(a), G.row(d), G.row(b)));
      }
      if (i == 0)
        worst = std::min(worst, ratio(Vec3(0, 0, 1), S.row(g.index(0, j)), S.row(g.index(0, jn)), north,
                                      G.row(g.index(0, j)), G.row(g.index(0, jn))));
      if (i == nt - 1)
        worst = std::min(worst, ratio(Vec3(0, 0, -1), S.row(g.index(nt - 1, jn)), S.row(g.index(nt - 1, j)), south,
                                      G.row(g.index(nt - 1, jn)), G.row(g.index(nt - 1, j))));
    }
  return worst;
}

// The scalar transforms as plain loops: the cos/sin tables of the transform, sums over j (or m)
// in order, then over the rings.
Eigen::MatrixXd plain_analyse_scalar(const Grid& g, int Lmax, const Eigen::MatrixXd& U, int L) {
  const int nt = g.n_theta(), np = g.n_phi();
  Eigen::MatrixXd out(basis::sh_count(L), U.cols());
  for (Eigen::Index c = 0; c < U.cols(); ++c) {
    Eigen::MatrixXd F(nt, 2 * (L + 1));
    for (int i = 0; i < nt; ++i)
      for (int m = 0; m <= L; ++m) {
        double sc = 0, ss = 0;
        for (int j = 0; j < np; ++j) {
          sc += U(g.index(i, j), c) * std::cos(m * g.phi(j));
          ss += U(g.index(i, j), c) * std::sin(m * g.phi(j));
        }
        F(i, 2 * m) = g.ring_weight(i) * sc;
        F(i, 2 * m + 1) = g.ring_weight(i) * ss;
      }
    for (int l = 0; l <= L; ++l)
      for (int m = 0; m <= l; ++m) {
        double A = 0, B = 0;
        for (int i = 0; i < nt; ++i) {
          const double p = basis::legendre(Lmax, g.theta(i)).P[basis::LegendreTable::at(l, m)];
          A += p * F(i, 2 * m);
          B += p * F(i, 2 * m + 1);
        }
        if (m == 0) {
          out(basis::sh_index(l, 0), c) = A;
        } else {
          out(basis::sh_index(l, m), c) = std::sqrt(2.0) * A;
          out(basis::sh_index(l, -m), c) = std::sqrt(2.0) * B;
        }
      }
  }
  return out;
}

Eigen::MatrixXd plain_synthesise_scalar(const Grid& g, int Lmax, const Eigen::MatrixXd& C, int L) {
  const int nt = g.n_theta(), np = g.n_phi();
  const double r2 = std::sqrt(2.0);
  Eigen::MatrixXd out(g.size(), C.cols());
  for (int i = 0; i < nt; ++i) {
    const basis::LegendreTable t = basis::legendre(Lmax, g.theta(i));
    for (Eigen::Index c = 0; c < C.cols(); ++c) {
      std::vector<double> ac(L + 1, 0.0), as(L + 1, 0.0);
      for (int l = 0; l <= L; ++l) {
        ac[0] += C(basis::sh_index(l, 0), c) * t.P[basis::LegendreTable::at(l, 0)];
        for (int m = 1; m <= l; ++m) {
          const double p = r2 * t.P[basis::LegendreTable::at(l, m)];
          ac[m] += C(basis::sh_index(l, m), c) * p;
          as[m] += C(basis::sh_index(l, -m), c) * p;
        }
      }
      for (int j = 0; j < np; ++j) {
        double v = 0;
        for (int m = 0; m <= L; ++m) v += ac[m] * std::cos(m * g.phi(j)) + as[m] * std::sin(m * g.phi(j));
        out(g.index(i, j), c) = v;
      }
    }
  }
  return out;
}

}  // namespace

TEST_CASE("central differences and the area factor are the plain per-node formulas bit for bit", "[kernels]") {
  for (const Grid& g : kernel_grids()) {
    INFO(g.n_theta() << " x " << g.n_phi());
    const Points f = random_surface(g, 11);
    CHECK(sphere::diff_theta(g, f) == plain_diff_theta(g, f));
    CHECK(sphere::diff_phi(g, f) == plain_diff_phi(g, f));
    const Eigen::VectorXd x = f.col(0);
    CHECK(sphere::diff_theta(g, x) == Eigen::VectorXd(plain_diff_theta(g, f).col(0)));
    CHECK(sphere::diff_phi(g, x) == Eigen::VectorXd(plain_diff_phi(g, f).col(0)));
    const Eigen::VectorXd af = plain_area_factor(g, f);
    CHECK(qmap::area_factor(g, f) == af);
    // QDerivative's own area factor (its ring kernel) and its derivatives
    const qmap::QDerivative dq(g, f);
    CHECK(dq.area_factor() == af);
    CHECK(dq.f_theta() == plain_diff_theta(g, f));
    CHECK(dq.f_phi() == plain_diff_phi(g, f));
  }
}

TEST_CASE("the bilinear look-up is the plain stencil bit for bit, at the poles and the seam too", "[kernels]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  for (const Grid& g : kernel_grids()) {
    INFO(g.n_theta() << " x " << g.n_phi());
    const Points f = random_surface(g, 3);
    Points q(700, 3);
    for (int p = 0; p < 600; ++p) q.row(p) = Vec3(nd(rng), nd(rng), nd(rng)).normalized().transpose();
    for (int p = 600; p < 700; ++p) {  // near the poles, on the seam phi = 0 and on the nodes
      const int kind = p % 4;
      if (kind == 0) q.row(p) = Vec3(1e-3 * nd(rng), 1e-3 * nd(rng), 1.0).normalized().transpose();
      if (kind == 1) q.row(p) = Vec3(1e-3 * nd(rng), 1e-3 * nd(rng), -1.0).normalized().transpose();
      if (kind == 2) q.row(p) = Vec3(1.0, (p % 3 - 1) * 1e-17, nd(rng)).normalized().transpose();
      if (kind == 3) q.row(p) = g.points().row(p % g.size());
    }
    CHECK(sphere::interpolate(g, f, q) == plain_interpolate(g, f, q));
  }
}

TEST_CASE("the smallest cell ratio with the grid's reference volumes is the plain one bit for bit", "[kernels]") {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> nd;
  for (const Grid& g : kernel_grids()) {
    INFO(g.n_theta() << " x " << g.n_phi());
    CHECK(g.triangle_volumes().size() == 2 * g.size());
    CHECK(sphere::min_jacobian(g, g.points()) == plain_min_jacobian(g, g.points()));
    Points G = g.points();
    for (int k = 0; k < g.size(); ++k) G.row(k) = (G.row(k) + 0.05 * Vec3(nd(rng), nd(rng), nd(rng)).transpose()).normalized();
    CHECK(sphere::min_jacobian(g, G) == plain_min_jacobian(g, G));
  }
}

TEST_CASE("the scalar harmonic transforms' ring sums are the plain loops bit for bit", "[kernels]") {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> nd;
  for (const Grid& g : {Grid(), Grid(7, 12), Grid(9, 34)}) {
    const int Lmax = 12;
    const basis::TangentTransform tr(g, Lmax);
    for (int L : {0, 3, Lmax}) {  // 2 (L + 1) = 2, 8 and 26 sums a ring: in blocks 8, 8 and 24 + 8
      INFO(g.n_theta() << " x " << g.n_phi() << ", L = " << L);
      Eigen::MatrixXd U(g.size(), 3), C(basis::sh_count(L), 2);
      for (Eigen::Index k = 0; k < U.size(); ++k) U.data()[k] = nd(rng);
      for (Eigen::Index k = 0; k < C.size(); ++k) C.data()[k] = nd(rng);
      CHECK(tr.analyse_scalar(U, L) == plain_analyse_scalar(g, Lmax, U, L));
      CHECK(tr.synthesise_scalar(C, L) == plain_synthesise_scalar(g, Lmax, C, L));
    }
  }
}

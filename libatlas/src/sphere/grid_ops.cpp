#include "atlas/sphere/grid_ops.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <numbers>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"
#include "angles.h"

namespace atlas::sphere {
namespace {

template <class M>
void require_rows(const Grid& g, const M& f, const char* what) {
  ATLAS_REQUIRE(f.rows() == g.size(), std::string(what) + ": field has " + std::to_string(f.rows()) +
                                          " rows, the grid has " + std::to_string(g.size()) + " nodes");
}

// Generic central difference in theta for a row-major N x C array (C = 3 or 1). A ring's nodes
// are contiguous, so an inner ring is one flat loop over its C n_phi numbers; the two rings next
// to the poles take their ghost neighbours across the pole. Every number is (f(dn) - f(up)) s.
template <class M>
M diff_theta_impl(const Grid& g, const M& f) {
  require_rows(g, f, "diff_theta");
  constexpr int C = M::ColsAtCompileTime;
  static_assert(C == 1 || C == 3, "diff_theta: N x 3 or N x 1 fields");
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dtheta());
  M out(f.rows(), f.cols());
  const double* fd = f.data();
  double* od = out.data();
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    if (i > 0 && i < nt - 1) {
      const double* up = fd + static_cast<Eigen::Index>(C) * g.index(i - 1, 0);
      const double* dn = fd + static_cast<Eigen::Index>(C) * g.index(i + 1, 0);
      double* o = od + static_cast<Eigen::Index>(C) * g.index(i, 0);
      for (int e = 0; e < C * np; ++e) o[e] = (dn[e] - up[e]) * s;
      continue;
    }
    for (int j = 0; j < np; ++j) {
      const int up = i > 0 ? g.index(i - 1, j) : g.index(0, g.across_pole(j));
      const int dn = i < nt - 1 ? g.index(i + 1, j) : g.index(nt - 1, g.across_pole(j));
      const int k = g.index(i, j);
      for (int c = 0; c < C; ++c) od[C * k + c] = (fd[C * dn + c] - fd[C * up + c]) * s;
    }
  }
  return out;
}

// The same in phi: within a ring (contiguous) a flat loop, the two seam columns on their own.
template <class M>
M diff_phi_impl(const Grid& g, const M& f) {
  require_rows(g, f, "diff_phi");
  constexpr int C = M::ColsAtCompileTime;
  static_assert(C == 1 || C == 3, "diff_phi: N x 3 or N x 1 fields");
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dphi());
  M out(f.rows(), f.cols());
  const double* fd = f.data();
  double* od = out.data();
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    const Eigen::Index r = static_cast<Eigen::Index>(C) * g.index(i, 0);  // the ring's first number
    const double* fr = fd + r;
    double* o = od + r;
    for (int c = 0; c < C; ++c) {  // j = 0 and j = np - 1
      o[c] = (fr[C + c] - fr[C * (np - 1) + c]) * s;
      o[C * (np - 1) + c] = (fr[c] - fr[C * (np - 2) + c]) * s;
    }
    for (int e = C; e < C * (np - 1); ++e) o[e] = (fr[e + C] - fr[e - C]) * s;
  }
  return out;
}

// Bilinear stencil of one query: four node indices and weights.
struct Stencil {
  int k[4];
  double w[4];
};

// floor(x) for |x| < 2^31 without a call or a rounding-mode instruction (baseline x86-64 has
// no roundsd): the same integer as static_cast<int>(std::floor(x))
[[gnu::always_inline]] inline int floor_int(double x) {
  const int i = static_cast<int>(x);  // truncates toward zero
  return static_cast<double>(i) > x ? i - 1 : i;
}

// t = theta / dtheta - 0.5, u = phi / dphi (detail::grid_coordinates). Inlined into the block
// loop of for_each_stencil; the arithmetic of the weights is that of the plain formula, so the
// numbers do not depend on the path taken (a ring pair inside the grid, or one across a pole).
[[gnu::always_inline]] inline Stencil stencil(const Grid& g, double t, double u) {
  const int nt = g.n_theta(), np = g.n_phi();
  const int i0 = std::clamp(floor_int(t), -1, nt - 1);
  const double a = std::clamp(t - i0, 0.0, 1.0);
  int j0 = floor_int(u);
  const double b = std::clamp(u - j0, 0.0, 1.0);
  // phi is in [0, 2 pi): j0 is in [0, np] (np only by round-off); no integer division on this hot path
  if (j0 >= np) j0 -= np;
  if (j0 < 0) j0 += np;
  const int j1 = g.next_column(j0);
  Stencil s;
  if (i0 >= 0 && i0 + 1 < nt) {  // both rings inside the grid (all but the polar caps)
    const int r = i0 * np;
    s.k[0] = r + j0;
    s.k[1] = r + j1;
    s.k[2] = r + np + j0;
    s.k[3] = r + np + j1;
  } else {
    auto node = [&](int i, int j) {
      if (i < 0) return g.index(0, g.across_pole(j));
      if (i >= nt) return g.index(nt - 1, g.across_pole(j));
      return g.index(i, j);
    };
    s.k[0] = node(i0, j0);
    s.k[1] = node(i0, j1);
    s.k[2] = node(i0 + 1, j0);
    s.k[3] = node(i0 + 1, j1);
  }
  s.w[0] = (1 - a) * (1 - b);
  s.w[1] = (1 - a) * b;
  s.w[2] = a * (1 - b);
  s.w[3] = a * b;
  return s;
}

// Calls fn(p, stencil of query p) for every row of queries (N x 3, row-major), in blocks whose
// angles are computed together (angles.h: vectorised); threads share the blocks (each query
// independent, so the result does not depend on the thread count).
template <class Fn>
void for_each_stencil(const Grid& g, const Points& queries, Fn fn) {
  constexpr int kBlock = 256;
  const int n = static_cast<int>(queries.rows());
  const int blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; ++b) {
    double t[kBlock], u[kBlock];
    const int p0 = b * kBlock, m = std::min(kBlock, n - p0);
    detail::grid_coordinates(queries.data() + 3 * static_cast<Eigen::Index>(p0), m, g.dtheta(), g.dphi(), t, u);
    for (int p = 0; p < m; ++p) fn(p0 + p, stencil(g, t[p], u[p]));
  }
}

}  // namespace

Points diff_theta(const Grid& g, const Points& f) { return diff_theta_impl(g, f); }
Points diff_phi(const Grid& g, const Points& f) { return diff_phi_impl(g, f); }
Eigen::VectorXd diff_theta(const Grid& g, const Eigen::VectorXd& u) { return diff_theta_impl(g, u); }
Eigen::VectorXd diff_phi(const Grid& g, const Eigen::VectorXd& u) { return diff_phi_impl(g, u); }

Eigen::VectorXd divergence_fd(const Grid& g, const Points& b) {
  const Points bt = diff_theta(g, b), bp = diff_phi(g, b);
  Eigen::VectorXd div(g.size());
  for (int i = 0; i < g.n_theta(); ++i) {
    const double inv_s = 1.0 / g.sin_theta()[i];
    for (int j = 0; j < g.n_phi(); ++j) {
      const int k = g.index(i, j);
      div[k] = g.e_theta().row(k).dot(bt.row(k)) + inv_s * g.e_phi().row(k).dot(bp.row(k));
    }
  }
  return div;
}

double integrate(const Grid& g, const Eigen::VectorXd& u) {
  require_rows(g, u, "integrate");
  // ring-wise sums in a fixed order (deterministic whatever the thread count)
  double total = 0.0;
  for (int i = 0; i < g.n_theta(); ++i) total += g.ring_weight(i) * u.segment(i * g.n_phi(), g.n_phi()).sum();
  return total;
}

double inner(const Grid& g, const Points& u, const Points& v) {
  require_rows(g, u, "inner");
  require_rows(g, v, "inner");
  double total = 0.0;
  const int np = g.n_phi();
  for (int i = 0; i < g.n_theta(); ++i)
    total += g.ring_weight(i) * u.middleRows(i * np, np).cwiseProduct(v.middleRows(i * np, np)).sum();
  return total;
}

double norm(const Grid& g, const Points& u) { return std::sqrt(inner(g, u, u)); }

Points interpolate(const Grid& g, const Points& f, const Points& queries) {
  require_rows(g, f, "interpolate");
  Points out(queries.rows(), 3);
  const double* fd = f.data();  // row-major: node k's coordinates at 3 k
  double* od = out.data();
  for_each_stencil(g, queries, [&](Eigen::Index p, const Stencil& s) {
    const double *f0 = fd + 3 * s.k[0], *f1 = fd + 3 * s.k[1], *f2 = fd + 3 * s.k[2], *f3 = fd + 3 * s.k[3];
    for (int c = 0; c < 3; ++c) od[3 * p + c] = s.w[0] * f0[c] + s.w[1] * f1[c] + s.w[2] * f2[c] + s.w[3] * f3[c];
  });
  return out;
}

Eigen::VectorXd interpolate(const Grid& g, const Eigen::VectorXd& u, const Points& queries) {
  require_rows(g, u, "interpolate");
  Eigen::VectorXd out(queries.rows());
  for_each_stencil(g, queries, [&](Eigen::Index p, const Stencil& s) {
    out[p] = s.w[0] * u[s.k[0]] + s.w[1] * u[s.k[1]] + s.w[2] * u[s.k[2]] + s.w[3] * u[s.k[3]];
  });
  return out;
}

Points restrict_nested(const Grid& fine, const Grid& coarse, const Points& f) {
  require_rows(fine, f, "restrict_nested");
  if (fine == coarse) return f;
  const int fac = fine.n_theta() / coarse.n_theta();
  ATLAS_REQUIRE(fac % 2 == 1 && fac * coarse.n_theta() == fine.n_theta() && fac * coarse.n_phi() == fine.n_phi(),
                "restrict_nested: the coarse grid's nodes are not nodes of the fine grid");
  Points out(coarse.size(), 3);
  for (int i = 0; i < coarse.n_theta(); ++i)
    for (int j = 0; j < coarse.n_phi(); ++j) out.row(coarse.index(i, j)) = f.row(fine.index(fac * i + fac / 2, fac * j));
  return out;
}

Points transfer(const Grid& from, const Grid& to, const Points& f) {
  require_rows(from, f, "transfer");
  if (nests(from, to)) return restrict_nested(from, to, f);
  return interpolate(from, f, to.points());
}

Points sample(const Grid& g, const std::function<Vec3(const Vec3&)>& fn) {
  Points out(g.size(), 3);
  for (int k = 0; k < g.size(); ++k) out.row(k) = fn(g.points().row(k).transpose()).transpose();
  return out;
}

}  // namespace atlas::sphere

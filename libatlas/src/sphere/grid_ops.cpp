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

// Generic central difference in theta for a row-major N x C array.
template <class M>
M diff_theta_impl(const Grid& g, const M& f) {
  require_rows(g, f, "diff_theta");
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dtheta());
  M out(f.rows(), f.cols());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int up = i > 0 ? g.index(i - 1, j) : g.index(0, g.across_pole(j));
      const int dn = i < nt - 1 ? g.index(i + 1, j) : g.index(nt - 1, g.across_pole(j));
      out.row(g.index(i, j)) = (f.row(dn) - f.row(up)) * s;
    }
  return out;
}

template <class M>
M diff_phi_impl(const Grid& g, const M& f) {
  require_rows(g, f, "diff_phi");
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dphi());
  M out(f.rows(), f.cols());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    const int r = g.index(i, 0);
    for (int j = 0; j < np; ++j) out.row(r + j) = (f.row(r + g.next_column(j)) - f.row(r + g.prev_column(j))) * s;
  }
  return out;
}

// Bilinear stencil of one query: four node indices and weights.
struct Stencil {
  int k[4];
  double w[4];
};

// t = theta / dtheta - 0.5, u = phi / dphi (detail::grid_coordinates)
Stencil stencil(const Grid& g, double t, double u) {
  const int nt = g.n_theta(), np = g.n_phi();
  int i0 = static_cast<int>(std::floor(t));
  i0 = std::clamp(i0, -1, nt - 1);
  const double a = std::clamp(t - i0, 0.0, 1.0);
  int j0 = static_cast<int>(std::floor(u));
  const double b = std::clamp(u - j0, 0.0, 1.0);
  // phi is in [0, 2 pi): j0 is in [0, np] (np only by round-off); no integer division on this hot path
  if (j0 >= np) j0 -= np;
  if (j0 < 0) j0 += np;
  const int j1 = g.next_column(j0);
  auto node = [&](int i, int j) {
    if (i < 0) return g.index(0, g.across_pole(j));
    if (i >= nt) return g.index(nt - 1, g.across_pole(j));
    return g.index(i, j);
  };
  Stencil s;
  s.k[0] = node(i0, j0);
  s.k[1] = node(i0, j1);
  s.k[2] = node(i0 + 1, j0);
  s.k[3] = node(i0 + 1, j1);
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
  for_each_stencil(g, queries, [&](Eigen::Index p, const Stencil& s) {
    out.row(p) = s.w[0] * f.row(s.k[0]) + s.w[1] * f.row(s.k[1]) + s.w[2] * f.row(s.k[2]) + s.w[3] * f.row(s.k[3]);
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

#include "atlas/qmap/q_derivative.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::qmap {
namespace {
constexpr double kMinArea = 1e-12;

// Transposes of the central differences of sphere/grid_ops.h (plain, unweighted sums).
Points diff_theta_t(const sphere::Grid& g, const Points& A) {
  const int nt = g.n_theta(), np = g.n_phi(), half = np / 2;
  const double s = 1.0 / (2.0 * g.dtheta());
  Points out = Points::Zero(g.size(), 3);
  // serial scatter keeps the summation order fixed (deterministic)
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int up = i > 0 ? g.index(i - 1, j) : g.index(0, (j + half) % np);
      const int dn = i < nt - 1 ? g.index(i + 1, j) : g.index(nt - 1, (j + half) % np);
      const auto a = A.row(g.index(i, j)) * s;
      out.row(dn) += a;
      out.row(up) -= a;
    }
  return out;
}

Points diff_phi_t(const sphere::Grid& g, const Points& B) {
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dphi());
  Points out(g.size(), 3);
  // (D^T B)_j = (B_{j-1} - B_{j+1}) s, periodic
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j)
      out.row(g.index(i, j)) = (B.row(g.index(i, (j + np - 1) % np)) - B.row(g.index(i, (j + 1) % np))) * s;
  return out;
}
}  // namespace

Points dq(const sphere::Grid& g, const Points& f, const Points& df) {
  ATLAS_REQUIRE(f.rows() == g.size() && df.rows() == g.size(), "dq: fields do not match the grid");
  const Points ft = sphere::diff_theta(g, f), fp = sphere::diff_phi(g, f);
  const Points dft = sphere::diff_theta(g, df), dfp = sphere::diff_phi(g, df);
  Points out(g.size(), 3);
  for (int k = 0; k < g.size(); ++k) {
    const double inv_s = 1.0 / g.sin_theta()[k / g.n_phi()];
    const Vec3 a = Vec3(ft.row(k)).cross(Vec3(fp.row(k))) * inv_s;
    const double na = std::max(a.norm(), kMinArea);
    const Vec3 da = (Vec3(dft.row(k)).cross(Vec3(fp.row(k))) + Vec3(ft.row(k)).cross(Vec3(dfp.row(k)))) * inv_s;
    const double sa = std::sqrt(na);
    out.row(k) = sa * df.row(k) + f.row(k) * (a.dot(da) / na / (2.0 * sa));
  }
  return out;
}

Points dq_adjoint(const sphere::Grid& g, const Points& f, const Points& u) {
  ATLAS_REQUIRE(f.rows() == g.size() && u.rows() == g.size(), "dq_adjoint: fields do not match the grid");
  const Points ft = sphere::diff_theta(g, f), fp = sphere::diff_phi(g, f);
  Points direct(g.size(), 3), A(g.size(), 3), B(g.size(), 3);
  for (int k = 0; k < g.size(); ++k) {
    const double w = g.weights()[k];
    const double inv_s = 1.0 / g.sin_theta()[k / g.n_phi()];
    const Vec3 a = Vec3(ft.row(k)).cross(Vec3(fp.row(k))) * inv_s;
    const double na = std::max(a.norm(), kMinArea);
    const double sa = std::sqrt(na);
    direct.row(k) = w * sa * u.row(k);
    // <u, f (n.da)/(2 sqrt|a|)> = beta . da, beta = (u.f) n / (2 sqrt|a|)
    const Vec3 beta = (u.row(k).dot(f.row(k)) / (2.0 * sa)) * (a / na) * inv_s;
    A.row(k) = w * Vec3(fp.row(k)).cross(beta);  // beta . (dft x fp) = dft . (fp x beta)
    B.row(k) = w * beta.cross(Vec3(ft.row(k)));   // beta . (ft x dfp) = dfp . (beta x ft)
  }
  Points out = direct + diff_theta_t(g, A) + diff_phi_t(g, B);
  for (int k = 0; k < g.size(); ++k) out.row(k) /= g.weights()[k];
  return out;
}

}  // namespace atlas::qmap

#include "atlas/qmap/q_derivative.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::qmap {
namespace {
constexpr double kMinArea = 1e-12;

// Transposes of the central differences of sphere/grid_ops.h (plain, unweighted sums), written
// as gathers so that every output node is computed independently (parallel, deterministic).
// D_theta f (i, j) = (f(dn) - f(up)) s with up/dn the ghost-aware neighbours; hence
// (D_theta^T A)(n) = s (sum of A over nodes whose dn is n - sum over nodes whose up is n).
Points diff_theta_t(const sphere::Grid& g, const Points& A) {
  const int nt = g.n_theta(), np = g.n_phi(), half = np / 2;
  const double s = 1.0 / (2.0 * g.dtheta());
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int jo = (j + half) % np;  // the column across the pole
      double acc[3] = {0, 0, 0};
      auto add = [&](int k, double sign) {
        for (int c = 0; c < 3; ++c) acc[c] += sign * A(k, c);
      };
      // nodes whose dn is (i, j)
      if (i > 0) add(g.index(i - 1, j), 1.0);
      if (i == nt - 1) add(g.index(nt - 1, jo), 1.0);
      // nodes whose up is (i, j)
      if (i < nt - 1) add(g.index(i + 1, j), -1.0);
      if (i == 0) add(g.index(0, jo), -1.0);
      const int k = g.index(i, j);
      for (int c = 0; c < 3; ++c) out(k, c) = acc[c] * s;
    }
  return out;
}

Points diff_phi_t(const sphere::Grid& g, const Points& B) {
  const int nt = g.n_theta(), np = g.n_phi();
  const double s = 1.0 / (2.0 * g.dphi());
  Points out(g.size(), 3);
  // (D^T B)_j = (B_{j-1} - B_{j+1}) s, periodic
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int k = g.index(i, j), km = g.index(i, (j + np - 1) % np), kp = g.index(i, (j + 1) % np);
      for (int c = 0; c < 3; ++c) out(k, c) = (B(km, c) - B(kp, c)) * s;
    }
  return out;
}
}  // namespace

Points dq(const sphere::Grid& g, const Points& f, const Points& df) {
  ATLAS_REQUIRE(f.rows() == g.size() && df.rows() == g.size(), "dq: fields do not match the grid");
  const Points ft = sphere::diff_theta(g, f), fp = sphere::diff_phi(g, f);
  const Points dft = sphere::diff_theta(g, df), dfp = sphere::diff_phi(g, df);
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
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
#pragma omp parallel for schedule(static)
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
  const Points dt = diff_theta_t(g, A), dp = diff_phi_t(g, B);
  Points out(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k) {
    const double inv_w = 1.0 / g.weights()[k];
    for (int c = 0; c < 3; ++c) out(k, c) = (direct(k, c) + dt(k, c) + dp(k, c)) * inv_w;
  }
  return out;
}

}  // namespace atlas::qmap

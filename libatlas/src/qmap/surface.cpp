#include "atlas/qmap/surface.h"

#include <cmath>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"
#include "area_kernels.h"

namespace atlas::qmap {

Points area_normal(const sphere::Grid& g, const Points& f) {
  const Points ft = sphere::diff_theta(g, f), fp = sphere::diff_phi(g, f);
  Points a(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < g.n_theta(); ++i) {
    const double inv_s = 1.0 / g.sin_theta()[i];
    for (int j = 0; j < g.n_phi(); ++j) {
      const int k = g.index(i, j);
      a.row(k) = ft.row(k).cross(fp.row(k)) * inv_s;
    }
  }
  return a;
}

Eigen::VectorXd area_factor(const sphere::Grid& g, const Points& f) {
  // area_normal's numbers, node by node in one pass (no f_theta, f_phi and a arrays): the q-map of
  // every trial surface of a registration or a path goes through here
  ATLAS_REQUIRE(f.rows() == g.size(), "area_factor: surface has " + std::to_string(f.rows()) + " rows, the grid has " +
                                          std::to_string(g.size()) + " nodes");
  const int nt = g.n_theta(), np = g.n_phi();
  const double st = 1.0 / (2.0 * g.dtheta()), sp = 1.0 / (2.0 * g.dphi());
  Eigen::VectorXd af(g.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    const double inv_s = 1.0 / g.sin_theta()[i];
    const int r = g.index(i, 0);
    // node r + j from its neighbours (those of sphere::diff_theta and diff_phi): rows up, dn of
    // the theta difference, jp, jm of the phi difference; the same arithmetic for every node
    auto node = [&](int j, int up, int dn, int jp, int jm) {
      using Row = Eigen::Map<const Vec3>;
      const double* fd = f.data();
      const Vec3 ft = (Row(fd + 3 * dn) - Row(fd + 3 * up)) * st;
      const Vec3 fp = (Row(fd + 3 * jp) - Row(fd + 3 * jm)) * sp;
      af[r + j] = (ft.cross(fp) * inv_s).norm();
    };
    if (i > 0 && i < nt - 1) {  // an inner ring: the neighbours without branches, but at the seam
      node(0, r - np, r + np, r + 1, r + np - 1);
      const double* fd = f.data() + 3 * static_cast<Eigen::Index>(r + 1);  // node (i, 1)
      detail::ring_area_factor(np - 2, fd - 3 * np, fd, fd + 3 * np, st, sp, inv_s, af.data() + r + 1);
      node(np - 1, r - 1, r + 2 * np - 1, r, r + np - 2);
    } else {
      for (int j = 0; j < np; ++j) {
        const int up = i > 0 ? g.index(i - 1, j) : g.index(0, g.across_pole(j));
        const int dn = i < nt - 1 ? g.index(i + 1, j) : g.index(nt - 1, g.across_pole(j));
        node(j, up, dn, r + g.next_column(j), r + g.prev_column(j));
      }
    }
  }
  return af;
}

double surface_area(const sphere::Grid& g, const Points& f) { return sphere::integrate(g, area_factor(g, f)); }

Vec3 centroid(const sphere::Grid& g, const Points& f) { return centroid(g, f, area_factor(g, f)); }

Vec3 centroid(const sphere::Grid& g, const Points& f, const Eigen::VectorXd& af) {
  ATLAS_REQUIRE(af.size() == f.rows(), "centroid: the area factor does not match the surface");
  const double A = sphere::integrate(g, af);
  Vec3 c;
  for (int d = 0; d < 3; ++d) c[d] = sphere::integrate(g, f.col(d).cwiseProduct(af)) / A;
  return c;
}

Points Normalisation::apply(const Points& p) const { return (p.rowwise() - centroid.transpose()) / scale; }

Points normalise(const sphere::Grid& g, const Points& f, Normalisation* info) {
  if (!f.allFinite()) throw NumericalError("normalise: the surface has non-finite values");
  const Vec3 c = centroid(g, f);
  const double A = surface_area(g, f);
  if (!(A > 0.0) || !std::isfinite(A)) throw NumericalError("normalise: the surface has zero or invalid area");
  Points out = (f.rowwise() - c.transpose()) / std::sqrt(A);
  Vec3 centre = c;
  if (c.norm() > 1e4 * std::sqrt(A)) {
    // far from the origin for its size (a mesh in scanner or world coordinates): the centroid's
    // sum of large terms leaves a residue of order u |c| / sqrt(A) (3e-8 at 3e8 for unit size, above
    // a pre-shape's tolerance); one more pass on the centred surface removes it. Nearer surfaces
    // (every path and registration surface) never come here, so their bits are unchanged.
    const Vec3 c2 = centroid(g, out);
    out.rowwise() -= c2.transpose();
    centre += std::sqrt(A) * c2;
  }
  if (info) {
    info->centroid = centre;
    info->scale = std::sqrt(A);
  }
  return out;
}

Points q_map(const sphere::Grid& g, const Points& f) {
  const Eigen::VectorXd af = area_factor(g, f);
  Points q(f.rows(), 3);
#pragma omp parallel for schedule(static)
  for (Eigen::Index k = 0; k < f.rows(); ++k) q.row(k) = std::sqrt(af[k]) * f.row(k);
  return q;
}

}  // namespace atlas::qmap

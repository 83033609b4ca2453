#include "floor_slide.h"

#include <algorithm>
#include <cmath>

#include "atlas/basis/tangent_basis.h"
#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::registration::detail {

std::vector<FloorCell> cells_below(const sphere::Grid& g, const Points& G, double band, int max_cells) {
  ATLAS_REQUIRE(G.rows() == g.size(), "cells_below: the map does not match the grid");
  const int nt = g.n_theta(), np = g.n_phi();
  const Vec3 north_sum = G.topRows(np).colwise().sum().transpose(), south_sum = G.bottomRows(np).colwise().sum().transpose();
  const Vec3 north_img = north_sum.normalized(), south_img = south_sum.normalized();
  const double* vol = g.triangle_volumes().data();
  const double* north_vol = vol + 2 * np * (nt - 1);
  const double* south_vol = north_vol + np;
  std::vector<FloorCell> cells;
  // the ratio a . (b x c) / reference exactly as min_jacobian computes it; a pole node (-1 north,
  // -2 south) is the normalised ring sum P = S / |S|
  auto consider = [&](int a, int b, int c, const Vec3& S, double reference) {
    const Vec3 A = a >= 0 ? Vec3(G.row(a)) : Vec3(a == -1 ? north_img : south_img), B = G.row(b), C = G.row(c);
    const double r = A.dot(B.cross(C)) / reference;
    if (!(r < band)) return;
    FloorCell cell;
    cell.node[0] = a;
    cell.node[1] = b;
    cell.node[2] = c;
    cell.ratio = r;
    cell.d_ratio[0] = B.cross(C) / reference;
    cell.d_ratio[1] = C.cross(A) / reference;
    cell.d_ratio[2] = A.cross(B) / reference;
    if (a < 0) {  // dP = (I - P P^T) dS / |S|
      const double n = S.norm();
      cell.d_pole = (cell.d_ratio[0] - A * A.dot(cell.d_ratio[0])) / n;
    }
    cells.push_back(cell);
  };
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const int jn = g.next_column(j);
      if (i + 1 < nt) {
        const int a = g.index(i, j), b = g.index(i, jn), c = g.index(i + 1, j), d = g.index(i + 1, jn);
        consider(a, c, d, Vec3::Zero(), vol[2 * a]);
        consider(a, d, b, Vec3::Zero(), vol[2 * a + 1]);
      }
      if (i == 0) consider(-1, g.index(0, j), g.index(0, jn), north_sum, north_vol[j]);
      if (i == nt - 1) consider(-2, g.index(nt - 1, jn), g.index(nt - 1, j), south_sum, south_vol[j]);
    }
  // the smallest first; stable, so equal ratios keep the loop's order
  std::stable_sort(cells.begin(), cells.end(), [](const FloorCell& x, const FloorCell& y) { return x.ratio < y.ratio; });
  if (static_cast<int>(cells.size()) > max_cells) cells.resize(static_cast<size_t>(std::max(max_cells, 0)));
  return cells;
}

std::vector<Eigen::VectorXd> ratio_gradients(const sphere::Grid& g, int degree, const std::vector<FloorCell>& cells,
                                             const std::function<Points(const Points&)>& image,
                                             const std::vector<int>& pinned) {
  const int np = g.n_phi();
  // the moving nodes the cells depend on, each once, in order of first appearance: a cell's own
  // nodes, and for a fan cell every node of its ring (the pole's image is their normalised sum)
  std::vector<int> at_node(static_cast<size_t>(g.size()), -1), nodes;
  for (int k : pinned) at_node[static_cast<size_t>(k)] = -2;  // held
  auto take = [&](int k) {
    if (at_node[static_cast<size_t>(k)] == -1) {
      at_node[static_cast<size_t>(k)] = static_cast<int>(nodes.size());
      nodes.push_back(k);
    }
  };
  auto ring_start = [&](int pole) { return pole == -1 ? 0 : (g.n_theta() - 1) * np; };
  for (const FloorCell& c : cells)
    for (int v = 0; v < 3; ++v) {
      if (c.node[v] >= 0) {
        take(c.node[v]);
      } else {
        for (int j = 0; j < np; ++j) take(ring_start(c.node[v]) + j);
      }
    }
  const int M = basis::tangent_basis_size(degree);
  std::vector<Eigen::VectorXd> out(cells.size(), Eigen::VectorXd::Zero(M));
  if (nodes.empty()) return out;
  const int P = static_cast<int>(nodes.size());
  // central differences of the image along e_theta and e_phi at each node, a quarter of a cell
  // each way (e_phi's step in arc length, so a quarter of the ring's spacing)
  Points queries(4 * P, 3), at(P, 3);
  std::vector<double> h_theta(static_cast<size_t>(P)), h_phi(static_cast<size_t>(P));
  for (int p = 0; p < P; ++p) {
    const int k = nodes[static_cast<size_t>(p)];
    const Vec3 s = g.points().row(k), et = g.e_theta().row(k), ep = g.e_phi().row(k);
    const double ht = 0.25 * g.dtheta(), hp = 0.25 * g.dphi() * g.sin_theta()[k / np];
    h_theta[static_cast<size_t>(p)] = ht;
    h_phi[static_cast<size_t>(p)] = hp;
    queries.row(4 * p + 0) = sphere::exp_map(s, ht * et).transpose();
    queries.row(4 * p + 1) = sphere::exp_map(s, -ht * et).transpose();
    queries.row(4 * p + 2) = sphere::exp_map(s, hp * ep).transpose();
    queries.row(4 * p + 3) = sphere::exp_map(s, -hp * ep).transpose();
    at.row(p) = s.transpose();
  }
  const Points img = image(queries);
  ATLAS_REQUIRE(img.rows() == queries.rows(), "ratio_gradients: the image function returned the wrong number of points");
  const Eigen::MatrixXd B = basis::tangent_fields_at(degree, at);  // (3P) x M
  // the tangent vector u with dr = u . v_k for a step v_k at node k, given dr/dG_k = w
  auto add = [&](Eigen::VectorXd& grad, int k, const Vec3& w) {
    const int p = at_node[static_cast<size_t>(k)];
    if (p < 0) return;  // held
    const size_t q = static_cast<size_t>(p);
    const Vec3 Jt = (img.row(4 * p).transpose() - img.row(4 * p + 1).transpose()) / (2 * h_theta[q]);
    const Vec3 Jp = (img.row(4 * p + 2).transpose() - img.row(4 * p + 3).transpose()) / (2 * h_phi[q]);
    const Vec3 u = w.dot(Jt) * Vec3(g.e_theta().row(k)) + w.dot(Jp) * Vec3(g.e_phi().row(k));
    grad.noalias() += B.middleRows(3 * p, 3).transpose() * u;
  };
  for (size_t c = 0; c < cells.size(); ++c)
    for (int v = 0; v < 3; ++v) {
      const int k = cells[c].node[v];
      if (k >= 0) {
        add(out[c], k, cells[c].d_ratio[v]);
      } else {
        for (int j = 0; j < np; ++j) add(out[c], ring_start(k) + j, cells[c].d_pole);
      }
    }
  return out;
}

Eigen::VectorXd nearest_in_cone(const Eigen::VectorXd& p, const std::vector<Eigen::VectorXd>& C) {
  for (const Eigen::VectorXd& c : C) ATLAS_REQUIRE(c.size() == p.size(), "nearest_in_cone: a constraint does not match the direction");
  Eigen::VectorXd d = p;
  std::vector<double> lambda(C.size(), 0.0), norm2(C.size());
  for (size_t c = 0; c < C.size(); ++c) norm2[c] = C[c].squaredNorm();
  const double tol = 1e-12 * std::max(p.norm(), 1e-300);
  for (int sweep = 0; sweep < 500; ++sweep) {
    double moved = 0;
    for (size_t c = 0; c < C.size(); ++c) {
      if (!(norm2[c] > 0)) continue;
      const double next = std::max(0.0, lambda[c] - C[c].dot(d) / norm2[c]);
      const double delta = next - lambda[c];
      if (delta != 0) {
        d += delta * C[c];
        lambda[c] = next;
        moved = std::max(moved, std::abs(delta) * std::sqrt(norm2[c]));
      }
    }
    if (moved <= tol) break;
  }
  return d;
}

}  // namespace atlas::registration::detail

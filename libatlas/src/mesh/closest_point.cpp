#include "atlas/mesh/closest_point.h"

#include <algorithm>
#include <limits>
#include <string>

#include "atlas/core/error.h"

namespace atlas::mesh {

Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) { bary = {1, 0, 0}; return a; }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) { bary = {0, 1, 0}; return b; }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    bary = {1 - v, v, 0};
    return a + v * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) { bary = {0, 0, 1}; return c; }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    bary = {1 - w, 0, w};
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary = {0, 1 - w, w};
    return b + w * (c - b);
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {  // degenerate triangle: nearest of the three vertices
    const double da = (p - a).squaredNorm(), db = (p - b).squaredNorm(), dc = (p - c).squaredNorm();
    if (da <= db && da <= dc) { bary = {1, 0, 0}; return a; }
    if (db <= dc) { bary = {0, 1, 0}; return b; }
    bary = {0, 0, 1};
    return c;
  }
  const double v = vb / sum, w = vc / sum;
  bary = {1 - v - w, v, w};
  return a + v * ab + w * ac;
}

ClosestPoint::ClosestPoint(const TriMesh& mesh) : mesh_(mesh) {
  const int nf = static_cast<int>(mesh_.F.rows());
  ATLAS_REQUIRE(nf > 0, "ClosestPoint: the mesh has no faces");
  ATLAS_REQUIRE(mesh_.F.minCoeff() >= 0 && mesh_.F.maxCoeff() < mesh_.V.rows(),
                "ClosestPoint: a face index is out of range");
  std::vector<Vec3> cen(nf);
  for (int f = 0; f < nf; ++f)
    cen[f] = (mesh_.V.row(mesh_.F(f, 0)) + mesh_.V.row(mesh_.F(f, 1)) + mesh_.V.row(mesh_.F(f, 2))).transpose() / 3.0;
  order_.resize(nf);
  for (int f = 0; f < nf; ++f) order_[f] = f;
  nodes_.reserve(2 * nf / 4 + 2);
  build(0, nf, cen);
}

int ClosestPoint::build(int begin, int end, std::vector<Vec3>& cen) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Eigen::AlignedBox3d box, cbox;
  for (int i = begin; i < end; ++i) {
    const int f = order_[i];
    for (int k = 0; k < 3; ++k) box.extend(mesh_.V.row(mesh_.F(f, k)).transpose());
    cbox.extend(cen[f]);
  }
  nodes_[id].box = box;
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  if (end - begin <= 4) return id;
  int axis;
  cbox.sizes().maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) { return cen[a][axis] < cen[b][axis] || (cen[a][axis] == cen[b][axis] && a < b); });
  const int l = build(begin, mid, cen);
  const int r = build(mid, end, cen);
  nodes_[id].left = l;
  nodes_[id].right = r;
  return id;
}

SurfacePoint ClosestPoint::query(const Vec3& p) const {
  SurfacePoint best;
  double best2 = std::numeric_limits<double>::infinity();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.box.squaredExteriorDistance(p) >= best2) continue;
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const int f = order_[i];
        Vec3 bary;
        const Vec3 q = closest_on_triangle(p, mesh_.V.row(mesh_.F(f, 0)), mesh_.V.row(mesh_.F(f, 1)),
                                           mesh_.V.row(mesh_.F(f, 2)), bary);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2 || (d2 == best2 && f < best.face)) {
          best2 = d2;
          best = {f, bary, q, 0.0};
        }
      }
      continue;
    }
    // nearer child last, so it is popped first
    const double dl = nodes_[n.left].box.squaredExteriorDistance(p), dr = nodes_[n.right].box.squaredExteriorDistance(p);
    if (dl < dr) {
      stack[top++] = n.right;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  best.distance = std::sqrt(best2);
  return best;
}

}  // namespace atlas::mesh

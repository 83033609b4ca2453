#include "atlas/param/spherical_mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::param {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kInsideTol = 1e-12;  // barycentric slack for points on edges and vertices
}  // namespace

SphericalMesh::SphericalMesh(mesh::TriMesh m, Points u) : mesh_(std::move(m)), sphere_(std::move(u)) {
  ATLAS_REQUIRE(sphere_.rows() == mesh_.V.rows(), "SphericalMesh: embedding has " + std::to_string(sphere_.rows()) +
                                                      " rows for " + std::to_string(mesh_.V.rows()) + " vertices");
  ATLAS_REQUIRE(mesh_.F.rows() > 0, "SphericalMesh: the mesh has no faces");
  for (Eigen::Index v = 0; v < sphere_.rows(); ++v)
    ATLAS_REQUIRE(std::abs(sphere_.row(v).norm() - 1) < 1e-9, "SphericalMesh: embedding vectors must be unit vectors");
  // buckets: about 2 faces per bucket, square-ish cells in (theta, phi)
  const double nb = std::max(16.0, std::sqrt(static_cast<double>(mesh_.F.rows()) / 4.0));
  nb_theta_ = static_cast<int>(nb);
  nb_phi_ = 2 * nb_theta_;
  buckets_.assign(static_cast<size_t>(nb_theta_) * nb_phi_, {});
  for (int f = 0; f < mesh_.F.rows(); ++f) {
    // the spherical triangle's (theta, phi) bounding box, handling the seam and the poles
    Vec3 p[3];
    double th[3], ph[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = sphere_.row(mesh_.F(f, k)).transpose();
      sphere::to_spherical(p[k], th[k], ph[k]);
    }
    double tmin = std::min({th[0], th[1], th[2]}), tmax = std::max({th[0], th[1], th[2]});
    // an edge bulges towards a pole: widen by the triangle's angular size
    const double size = std::max({sphere::angle_between(p[0], p[1]), sphere::angle_between(p[1], p[2]),
                                  sphere::angle_between(p[2], p[0])});
    tmin = std::max(0.0, tmin - 0.5 * size);
    tmax = std::min(kPi, tmax + 0.5 * size);
    // does the (positively oriented) spherical triangle contain a pole?
    auto contains = [&](const Vec3& z) {
      return p[0].cross(p[1]).dot(z) >= 0 && p[1].cross(p[2]).dot(z) >= 0 && p[2].cross(p[0]).dot(z) >= 0;
    };
    const bool has_north = contains(Vec3(0, 0, 1)), has_south = contains(Vec3(0, 0, -1));
    if (has_north) tmin = 0;
    if (has_south) tmax = kPi;
    double pmin = 0, pmax = 2 * kPi;
    const bool full = has_north || has_south || tmin < 1e-9 || tmax > kPi - 1e-9;
    if (!full) {
      // smallest arc containing the three azimuths
      double a[3] = {ph[0], ph[1], ph[2]};
      std::sort(a, a + 3);
      const double gaps[3] = {a[1] - a[0], a[2] - a[1], a[0] + 2 * kPi - a[2]};
      const int g = static_cast<int>(std::max_element(gaps, gaps + 3) - gaps);
      pmin = a[(g + 1) % 3];
      pmax = pmin + 2 * kPi - gaps[g];
      const double widen = 0.5 * size / std::max(std::sin(tmin), std::sin(tmax)) + 1e-9;
      pmin -= widen;
      pmax += widen;
      if (pmax - pmin >= 2 * kPi) {
        pmin = 0;
        pmax = 2 * kPi;
      }
    }
    const int i0 = std::clamp(static_cast<int>(tmin / kPi * nb_theta_), 0, nb_theta_ - 1);
    const int i1 = std::clamp(static_cast<int>(tmax / kPi * nb_theta_), 0, nb_theta_ - 1);
    const double dp = 2 * kPi / nb_phi_;
    const int j0 = static_cast<int>(std::floor(pmin / dp)), j1 = static_cast<int>(std::floor(pmax / dp));
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= std::min(j1, j0 + nb_phi_ - 1); ++j)
        buckets_[static_cast<size_t>(i) * nb_phi_ + ((j % nb_phi_) + nb_phi_) % nb_phi_].push_back(f);
  }
}

int SphericalMesh::bucket_of(double theta, double phi) const {
  const int i = std::clamp(static_cast<int>(theta / kPi * nb_theta_), 0, nb_theta_ - 1);
  const int j = std::clamp(static_cast<int>(phi / (2 * kPi) * nb_phi_), 0, nb_phi_ - 1);
  return i * nb_phi_ + j;
}

namespace {
// Barycentric coordinates of the ray through s on the flat triangle (a, b, c); false if the ray
// misses it (or points away).
bool chord_bary(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& s, Vec3& bary) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 pv = s.cross(e2);
  const double det = e1.dot(pv);
  if (std::abs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const Vec3 tv = -a;  // ray origin 0
  const double u = tv.dot(pv) * inv;
  const Vec3 qv = tv.cross(e1);
  const double v = s.dot(qv) * inv;
  const double t = e2.dot(qv) * inv;
  if (t <= 0) return false;
  bary = Vec3(1 - u - v, u, v);
  return bary.minCoeff() >= -kInsideTol;
}
}  // namespace

int SphericalMesh::locate(const Vec3& s, Vec3& bary) const {
  double theta, phi;
  sphere::to_spherical(s, theta, phi);
  for (int f : buckets_[bucket_of(theta, phi)]) {
    const Vec3 a = sphere_.row(mesh_.F(f, 0)), b = sphere_.row(mesh_.F(f, 1)), c = sphere_.row(mesh_.F(f, 2));
    if (chord_bary(a, b, c, s, bary)) return f;
  }
  return -1;
}

// the face and clamped barycentric weights that evaluate() uses at a query point
int SphericalMesh::weights(const Vec3& query, Vec3& bary) const {
  const Vec3 s = query.normalized();
  int f = locate(s, bary);
  if (f < 0) {  // a gap: nearest face centroid by chord distance (rare; O(#F))
    double best = std::numeric_limits<double>::infinity();
    for (int g = 0; g < mesh_.F.rows(); ++g) {
      const Vec3 c = (sphere_.row(mesh_.F(g, 0)) + sphere_.row(mesh_.F(g, 1)) + sphere_.row(mesh_.F(g, 2))).normalized();
      const double d = (c - s).squaredNorm();
      if (d < best) {
        best = d;
        f = g;
      }
    }
    bary = Vec3::Constant(1.0 / 3.0);
  }
  bary = bary.cwiseMax(0.0);
  bary /= bary.sum();
  return f;
}

Points SphericalMesh::evaluate(const Points& q) const {
  Points out(q.rows(), 3);
#pragma omp parallel for schedule(static)
  for (Eigen::Index p = 0; p < q.rows(); ++p) {
    Vec3 bary;
    const int f = weights(q.row(p).transpose(), bary);
    out.row(p) = bary[0] * mesh_.V.row(mesh_.F(f, 0)) + bary[1] * mesh_.V.row(mesh_.F(f, 1)) +
                 bary[2] * mesh_.V.row(mesh_.F(f, 2));
  }
  return out;
}

Eigen::MatrixXd SphericalMesh::interpolate(const Points& q, const Eigen::MatrixXd& values) const {
  ATLAS_REQUIRE(values.rows() == mesh_.V.rows(), "SphericalMesh::interpolate: " + std::to_string(values.rows()) +
                                                     " value rows for " + std::to_string(mesh_.V.rows()) + " vertices");
  Eigen::MatrixXd out(q.rows(), values.cols());
#pragma omp parallel for schedule(static)
  for (Eigen::Index p = 0; p < q.rows(); ++p) {
    Vec3 bary;
    const int f = weights(q.row(p).transpose(), bary);
    out.row(p) = bary[0] * values.row(mesh_.F(f, 0)) + bary[1] * values.row(mesh_.F(f, 1)) + bary[2] * values.row(mesh_.F(f, 2));
  }
  return out;
}

int SphericalMesh::flipped_triangles() const { return tipped_faces(mesh_.F, sphere_); }

int tipped_faces(const Faces& F, const Points& U) {
  int n = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = U.row(F(f, 0)), b = U.row(F(f, 1)), c = U.row(F(f, 2));
    if (!(a.dot(b.cross(c)) > 0)) ++n;
  }
  return n;
}

}  // namespace atlas::param

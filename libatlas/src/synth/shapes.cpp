#include "atlas/synth/shapes.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "atlas/basis/real_sh.h"
#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"

namespace atlas::synth {
namespace {

constexpr double kPi = std::numbers::pi;

Points rows(const std::vector<Vec3>& v) {
  Points p(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) p.row(i) = v[i].normalized();
  return p;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

Eigen::Matrix3d axis_rotation(const Vec3& axis, double angle) {
  if (axis.norm() < 1e-15 || angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

// Standard normal deviates from a 64-bit generator by Box-Muller (portable, unlike
// std::normal_distribution whose output differs between standard libraries).
double normal(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// One limb: a tube around a bent centreline with a hemispherical tip, grown from a cap of the
// sphere of angular radius `cap` around `dir`, blended into the body near the cap's rim.
struct Limb {
  Vec3 dir;            // cap centre on S^2 (the tip's parameter position)
  double cap;          // angular radius of the cap (rad)
  Vec3 t1, t2;         // tangent frame at dir (t1 x t2 = dir)
  Vec3 base;           // centreline start on the body
  double length;
  double r0, r1;       // base and tip radius
  std::vector<Vec3> c, d, e1, e2;  // centreline samples, directions and frames, u in [0, 1]
  static constexpr double kTip = 0.12, kTube = 0.75;  // v thresholds: tip cap | tube | blend
};

Limb make_limb(const std::array<double, 3>& B, const Vec3& dir, double cap, const Vec3& main_dir, double length,
               const Vec3& bend_axis, double bend, double radius_scale, double taper) {
  Limb L;
  L.dir = dir.normalized();
  L.cap = cap;
  sphere::tangent_frame(L.dir, L.t1, L.t2);
  const Vec3 Bv(B[0], B[1], B[2]);
  auto body = [&](const Vec3& s) { return Vec3(Bv.cwiseProduct(s)); };
  L.base = body(L.dir);
  const Vec3 normal = L.dir.cwiseQuotient(Bv).normalized();
  // base radius: a fraction of the distance from the base to the body ring at the cap rim
  double rim = 0.0;
  for (int k = 0; k < 16; ++k) {
    const double psi = 2.0 * kPi * k / 16;
    const Vec3 s = sphere::exp_map(L.dir, cap * (std::cos(psi) * L.t1 + std::sin(psi) * L.t2));
    rim += (body(s) - L.base).norm() / 16;
  }
  L.r0 = 0.62 * rim * radius_scale;
  L.r1 = L.r0 * taper;
  L.length = length;
  // frame at the base: e1 along the body image of t1, orthogonal to the normal
  Vec3 e1 = Bv.cwiseProduct(L.t1);
  e1 = (e1 - e1.dot(normal) * normal).normalized();
  const Vec3 e2 = normal.cross(e1);
  const Vec3 md = main_dir.normalized();
  const Vec3 turn_axis = normal.cross(md);
  const double turn = std::atan2(turn_axis.norm(), normal.dot(md));
  const int n = 257;
  L.c.resize(n);
  L.d.resize(n);
  L.e1.resize(n);
  L.e2.resize(n);
  for (int i = 0; i < n; ++i) {
    const double u = double(i) / (n - 1);
    const Eigen::Matrix3d R0 = axis_rotation(turn_axis, turn * smoothstep(u / 0.2));
    const Eigen::Matrix3d R1 = axis_rotation(bend_axis, bend * smoothstep((u - 0.45) / 0.2));
    const Eigen::Matrix3d R = R1 * R0;
    L.d[i] = R * normal;
    L.e1[i] = R * e1;
    L.e2[i] = R * e2;
  }
  L.c[0] = L.base;
  for (int i = 1; i < n; ++i) L.c[i] = L.c[i - 1] + 0.5 * (L.d[i] + L.d[i - 1]) * (length / (n - 1));
  return L;
}

// Centreline quantities at u in [0, 1] by linear interpolation of the samples.
void centreline(const Limb& L, double u, Vec3& c, Vec3& d, Vec3& e1, Vec3& e2) {
  const int n = static_cast<int>(L.c.size());
  const double x = std::clamp(u, 0.0, 1.0) * (n - 1);
  const int i = std::min(static_cast<int>(x), n - 2);
  const double a = x - i;
  c = (1 - a) * L.c[i] + a * L.c[i + 1];
  d = ((1 - a) * L.d[i] + a * L.d[i + 1]).normalized();
  e1 = (1 - a) * L.e1[i] + a * L.e1[i + 1];
  e1 = (e1 - e1.dot(d) * d).normalized();
  e2 = d.cross(e1);
}

// Position of sphere point s on limb L, or false if s is outside the limb's cap.
bool limb_point(const Limb& L, const Vec3& s, const Vec3& body_point, Vec3& out) {
  const double alpha = sphere::angle_between(L.dir, s);
  if (alpha >= L.cap) return false;
  const double v = alpha / L.cap;
  const double psi = std::atan2(s.dot(L.t2), s.dot(L.t1));
  const double cp = std::cos(psi), sp = std::sin(psi);
  Vec3 c, d, e1, e2;
  if (v <= Limb::kTip) {
    centreline(L, 1.0, c, d, e1, e2);
    const double chi = 0.5 * kPi * v / Limb::kTip;
    out = c + L.r1 * (std::sin(chi) * (cp * e1 + sp * e2) + std::cos(chi) * d);
    return true;
  }
  if (v <= Limb::kTube) {
    const double u = (Limb::kTube - v) / (Limb::kTube - Limb::kTip);
    centreline(L, u, c, d, e1, e2);
    const double r = L.r0 + (L.r1 - L.r0) * u;
    out = c + r * (cp * e1 + sp * e2);
    return true;
  }
  centreline(L, 0.0, c, d, e1, e2);
  const Vec3 ring = c + L.r0 * (cp * e1 + sp * e2);
  const double w = smoothstep((v - Limb::kTube) / (1.0 - Limb::kTube));
  out = (1 - w) * ring + w * body_point;
  return true;
}

}  // namespace

Points SyntheticShape::landmarks() const {
  Points p(landmark_params.rows(), 3);
  for (Eigen::Index k = 0; k < landmark_params.rows(); ++k) p.row(k) = f(landmark_params.row(k).transpose());
  return p;
}

SyntheticShape unit_sphere() {
  SyntheticShape s = ellipsoid(1, 1, 1);
  s.name = "sphere";
  return s;
}

SyntheticShape ellipsoid(double a, double b, double c) {
  ATLAS_REQUIRE(a > 0 && b > 0 && c > 0, "ellipsoid: semi-axes must be positive");
  SyntheticShape s;
  s.name = "ellipsoid";
  const Vec3 axes(a, b, c);
  s.f = [axes](const Vec3& p) { return Vec3(axes.cwiseProduct(p)); };
  // tilted octahedron directions (none at a pole)
  s.landmark_names = {"px", "nx", "py", "ny", "pz", "nz"};
  const Eigen::Matrix3d R = axis_rotation(Vec3(1, 1, 0), 0.3);
  s.landmark_params = rows({R * Vec3(1, 0, 0), R * Vec3(-1, 0, 0), R * Vec3(0, 1, 0), R * Vec3(0, -1, 0),
                            R * Vec3(0, 0, 1), R * Vec3(0, 0, -1)});
  return s;
}

double ellipsoid_area(double a, double b, double c) {
  ATLAS_REQUIRE(a > 0 && b > 0 && c > 0, "ellipsoid_area: semi-axes must be positive");
  double ax[3] = {a, b, c};
  std::sort(ax, ax + 3, std::greater<double>());
  const double A = ax[0], Bb = ax[1], C = ax[2];
  if (A - C < 1e-14 * A) return 4.0 * kPi * A * A;
  const double phi = std::acos(C / A);
  const double k2 = (A * A * (Bb * Bb - C * C)) / (Bb * Bb * (A * A - C * C));
  const double k = std::sqrt(std::clamp(k2, 0.0, 1.0));
  const double s = std::sin(phi), co = std::cos(phi);
  return 2.0 * kPi * C * C +
         2.0 * kPi * A * Bb / s * (std::ellint_2(k, phi) * s * s + std::ellint_1(k, phi) * co * co);
}

SyntheticShape star_shape(const StarOptions& o) {
  ATLAS_REQUIRE(o.max_degree >= 1 && o.max_degree <= 30, "star_shape: max_degree must be in [1, 30]");
  ATLAS_REQUIRE(o.amplitude >= 0 && o.amplitude < 1, "star_shape: amplitude must be in [0, 1)");
  std::mt19937_64 rng(o.seed);
  const int n = basis::sh_count(o.max_degree);
  Eigen::VectorXd coef = Eigen::VectorXd::Zero(n);
  double ss = 0;
  for (int l = 1; l <= o.max_degree; ++l)
    for (int m = -l; m <= l; ++m) {
      coef[basis::sh_index(l, m)] = normal(rng) / l;
      ss += coef[basis::sh_index(l, m)] * coef[basis::sh_index(l, m)];
    }
  // RMS of sum c Y over S^2 is sqrt(sum c^2 / (4 pi)); scale to the amplitude
  if (ss > 0) coef *= o.amplitude / std::sqrt(ss / (4.0 * kPi));
  const int L = o.max_degree;
  auto radius = [coef, L](const Vec3& p) {
    Points q(1, 3);
    q.row(0) = p.transpose();
    const double r = 1.0 + (basis::sh_values(L, q) * coef)(0, 0);
    return std::max(r, 0.3);
  };
  SyntheticShape s = ellipsoid(1, 1, 1);
  s.name = "star" + std::to_string(o.seed);
  s.f = [radius](const Vec3& p) { return Vec3(radius(p) * p); };
  return s;
}

SyntheticShape creature(const CreatureOptions& o) {
  ATLAS_REQUIRE(o.leg_length > 0 && o.tail_length > 0 && o.neck_length > 0, "creature: limb lengths must be positive");
  ATLAS_REQUIRE(o.thickness > 0.1 && o.thickness < 3, "creature: thickness must be in (0.1, 3)");
  const auto B = o.body;
  const double deg = kPi / 180.0;
  std::vector<Limb> limbs;
  // head and tail on the x-z mirror plane, legs symmetric in y
  limbs.push_back(make_limb(B, Vec3(0.95, 0, 0.30), 0.50, Vec3(1, 0, 0.7), o.neck_length, Vec3(0, 1, 0),
                            o.neck_bend_deg * deg, 1.05 * o.thickness, 0.75));
  limbs.push_back(make_limb(B, Vec3(-1, 0, 0.20), 0.36, Vec3(-1, 0, 0.35), o.tail_length, Vec3(0, 1, 0),
                            o.tail_bend_deg * deg, 0.8 * o.thickness, 0.45));
  const Vec3 leg_dirs[4] = {{0.55, 0.5, -0.65}, {0.55, -0.5, -0.65}, {-0.55, 0.5, -0.65}, {-0.55, -0.5, -0.65}};
  ATLAS_REQUIRE(o.missing_leg >= -1 && o.missing_leg < 4, "creature: missing_leg must be -1 or 0..3");
  for (int k = 0; k < 4; ++k) {
    if (k == o.missing_leg) continue;
    const double side = leg_dirs[k].y() > 0 ? 1.0 : -1.0;
    // knee: rotation about -y swings the lower leg towards +x for positive angles
    limbs.push_back(make_limb(B, leg_dirs[k], 0.45, Vec3(0, 0.12 * side, -1), o.leg_length, Vec3(0, -1, 0),
                              o.leg_bend_deg[k] * deg, 0.9 * o.thickness, 0.7));
  }
  SyntheticShape s;
  s.name = "creature";
  const Vec3 Bv(B[0], B[1], B[2]);
  s.f = [limbs, Bv](const Vec3& p) {
    const Vec3 body_point = Bv.cwiseProduct(p);
    Vec3 out;
    for (const Limb& L : limbs)
      if (limb_point(L, p, body_point, out)) return out;
    return body_point;
  };
  s.landmark_names = {"head", "tail", "front_left_foot", "front_right_foot", "hind_left_foot", "hind_right_foot"};
  std::vector<Vec3> dirs;
  for (const Limb& L : limbs) dirs.push_back(L.dir);
  s.landmark_params = rows(dirs);
  s.mirror_pairs = {{2, 3}, {4, 5}};
  if (o.missing_leg >= 0) {  // that foot's landmark is gone, and with it its mirror pair
    s.landmark_names.erase(s.landmark_names.begin() + 2 + o.missing_leg);
    s.mirror_pairs = {o.missing_leg < 2 ? std::pair<int, int>{3, 4} : std::pair<int, int>{2, 3}};
  }
  return s;
}

Points sample_grid(const sphere::Grid& grid, const SyntheticShape& shape) { return sphere::sample(grid, shape.f); }

SyntheticMesh sample_mesh(const SyntheticShape& shape, int subdivisions) {
  mesh::TriMesh ico = icosphere(subdivisions);
  std::vector<Vec3> verts(ico.V.rows());
  for (Eigen::Index i = 0; i < ico.V.rows(); ++i) verts[i] = ico.V.row(i).transpose();
  std::vector<std::array<int, 3>> faces(ico.F.rows());
  for (Eigen::Index i = 0; i < ico.F.rows(); ++i) faces[i] = {ico.F(i, 0), ico.F(i, 1), ico.F(i, 2)};
  SyntheticMesh out;
  for (Eigen::Index k = 0; k < shape.landmark_params.rows(); ++k) {
    const Vec3 p = shape.landmark_params.row(k).transpose().normalized();
    int found = -1;
    for (size_t v = 0; v < verts.size(); ++v)
      if ((verts[v] - p).norm() < 1e-12) found = static_cast<int>(v);
    if (found < 0) {
      for (size_t f = 0; f < faces.size() && found < 0; ++f) {
        const auto t = faces[f];
        const Vec3 &a = verts[t[0]], &b = verts[t[1]], &c = verts[t[2]];
        const double e[3] = {a.cross(b).dot(p), b.cross(c).dot(p), c.cross(a).dot(p)};
        constexpr double kOnEdge = 1e-12;
        if (e[0] < -kOnEdge || e[1] < -kOnEdge || e[2] < -kOnEdge || (a + b + c).dot(p) <= 0) continue;
        const int id = static_cast<int>(verts.size());
        verts.push_back(p);
        int edge = -1;  // p on the edge (t[k], t[k+1]): split that edge and both faces beside it
        for (int k = 0; k < 3; ++k)
          if (std::abs(e[k]) <= kOnEdge) edge = k;
        if (edge < 0) {
          faces[f] = {t[0], t[1], id};
          faces.push_back({t[1], t[2], id});
          faces.push_back({t[2], t[0], id});
        } else {
          const int u = t[edge], v = t[(edge + 1) % 3], w = t[(edge + 2) % 3];
          faces[f] = {u, id, w};
          faces.push_back({id, v, w});
          for (size_t g = 0; g < faces.size(); ++g) {  // the neighbour has the edge as (v, u)
            const auto n = faces[g];
            for (int k = 0; k < 3; ++k)
              if (n[k] == v && n[(k + 1) % 3] == u) {
                const int x = n[(k + 2) % 3];
                faces[g] = {v, id, x};
                faces.push_back({id, u, x});
                g = faces.size();
                break;
              }
          }
        }
        found = id;
      }
    }
    if (found < 0) throw NumericalError("sample_mesh: could not insert landmark " + std::to_string(k));
    out.landmark_vertices.push_back(found);
  }
  out.on_sphere.resize(static_cast<Eigen::Index>(verts.size()), 3);
  out.mesh.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t v = 0; v < verts.size(); ++v) {
    out.on_sphere.row(v) = verts[v].transpose();
    out.mesh.V.row(v) = shape.f(verts[v]).transpose();
  }
  out.mesh.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) out.mesh.F.row(f) << faces[f][0], faces[f][1], faces[f][2];
  return out;
}

}  // namespace atlas::synth

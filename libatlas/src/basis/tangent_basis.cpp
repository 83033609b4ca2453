#include "atlas/basis/tangent_basis.h"

#include <cmath>
#include <string>

#include "atlas/basis/real_sh.h"
#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"

namespace atlas::basis {

FieldIndex field_index(int k) {
  ATLAS_REQUIRE(k >= 0, "field_index: negative field number");
  FieldIndex f;
  f.kind = (k % 2) ? FieldKind::Curl : FieldKind::Gradient;
  const int s = k / 2 + 1;  // = l*l + l + m
  int l = 1;
  while ((l + 1) * (l + 1) <= s) ++l;
  f.l = l;
  f.m = s - l * l - l;
  return f;
}

namespace {

// Fill the 3 Cartesian components of every field at one point, given Y derivatives there.
void fields_at_point(int L, const ShDerivatives& d, Eigen::Index p, const Vec3& et, const Vec3& ep,
                     double* out, Eigen::Index stride) {
  for (int l = 1; l <= L; ++l) {
    const double inv = 1.0 / std::sqrt(double(l) * (l + 1));
    for (int m = -l; m <= l; ++m) {
      const int j = sh_index(l, m);
      const double gt = d.d_theta(p, j) * inv, gp = d.d_phi_sin(p, j) * inv;
      const Vec3 grad = gt * et + gp * ep;
      const Vec3 curl = -gp * et + gt * ep;  // e_r x (gt e_theta + gp e_phi)
      const int kg = field_number(l, m, FieldKind::Gradient);
      for (int c = 0; c < 3; ++c) {
        out[c + kg * stride] = grad[c];
        out[c + (kg + 1) * stride] = curl[c];
      }
    }
  }
}

void frame(const Vec3& s, Vec3& et, Vec3& ep) {
  double theta, phi;
  sphere::to_spherical(s, theta, phi);
  et = Vec3(std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi), -std::sin(theta));
  ep = Vec3(-std::sin(phi), std::cos(phi), 0.0);
}

}  // namespace

Eigen::MatrixXd tangent_fields_at(int L, const Points& points) {
  ATLAS_REQUIRE(L >= 1 && L <= 100, "tangent_fields_at: degree must be in [1, 100], got " + std::to_string(L));
  const ShDerivatives d = sh_derivatives(L, points);
  const int M = tangent_basis_size(L);
  Eigen::MatrixXd out(3 * points.rows(), M);
  for (Eigen::Index p = 0; p < points.rows(); ++p) {
    Vec3 et, ep;
    frame(points.row(p).normalized().transpose(), et, ep);
    fields_at_point(L, d, p, et, ep, out.data() + 3 * p, out.rows());
  }
  return out;
}

Points tangent_field_at(int L, const Eigen::VectorXd& c, const Points& points) {
  ATLAS_REQUIRE(L >= 1 && L <= 100, "tangent_field_at: degree must be in [1, 100], got " + std::to_string(L));
  ATLAS_REQUIRE(c.size() <= tangent_basis_size(L), "tangent_field_at: more coefficients than fields of degree <= L");
  // v = sum_lm (g_lm grad Y_lm + c_lm e_r x grad Y_lm) / sqrt(l(l+1)): two scalar sums of the
  // derivatives, then the frame: v = (Dt g - Dp c) e_theta + (Dp g + Dt c) e_phi
  const int nY = sh_count(L);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(nY), r = Eigen::VectorXd::Zero(nY);
  for (int k = 0; k < c.size(); ++k) {
    const FieldIndex f = field_index(k);
    const double inv = 1.0 / std::sqrt(double(f.l) * (f.l + 1));
    (f.kind == FieldKind::Gradient ? g : r)[sh_index(f.l, f.m)] = c[k] * inv;
  }
  const ShDerivatives d = sh_derivatives(L, points);
  const Eigen::VectorXd at = d.d_theta * g - d.d_phi_sin * r, ap = d.d_phi_sin * g + d.d_theta * r;
  Points out(points.rows(), 3);
  for (Eigen::Index p = 0; p < points.rows(); ++p) {
    Vec3 et, ep;
    frame(points.row(p).normalized().transpose(), et, ep);
    out.row(p) = (at[p] * et + ap[p] * ep).transpose();
  }
  return out;
}

TangentBasis::TangentBasis(const sphere::Grid& grid, int L) : grid_(grid), max_degree_(L) {
  ATLAS_REQUIRE(L >= 1 && L <= 100, "TangentBasis: degree must be in [1, 100], got " + std::to_string(L));
  const int N = grid.size(), M = tangent_basis_size(L);
  const ShDerivatives d = sh_derivatives(L, grid.points());
  fields_.resize(3 * N, M);
  div_.setZero(N, M);
#pragma omp parallel for schedule(static)
  for (int p = 0; p < N; ++p)
    fields_at_point(L, d, p, grid.e_theta().row(p).transpose(), grid.e_phi().row(p).transpose(),
                    fields_.data() + 3 * p, fields_.rows());
  for (int l = 1; l <= L; ++l)
    for (int m = -l; m <= l; ++m)
      div_.col(field_number(l, m, FieldKind::Gradient)) = -std::sqrt(double(l) * (l + 1)) * d.Y.col(sh_index(l, m));
}

Points TangentBasis::field(int k) const {
  ATLAS_REQUIRE(k >= 0 && k < size(), "TangentBasis::field: index out of range");
  return Eigen::Map<const Points>(fields_.col(k).data(), grid_.size(), 3);
}

Points TangentBasis::combine(const Eigen::VectorXd& c) const {
  ATLAS_REQUIRE(c.size() <= size(), "TangentBasis::combine: more coefficients than fields");
  const Eigen::VectorXd flat = fields_.leftCols(c.size()) * c;
  return Eigen::Map<const Points>(flat.data(), grid_.size(), 3);
}

Eigen::VectorXd TangentBasis::project(const Points& u, int count) const {
  ATLAS_REQUIRE(u.rows() == grid_.size(), "TangentBasis::project: field size does not match the grid");
  if (count < 0) count = size();
  ATLAS_REQUIRE(count <= size(), "TangentBasis::project: count exceeds the basis size");
  Points wu = u;
  for (int k = 0; k < grid_.size(); ++k) wu.row(k) *= grid_.weights()[k];
  const Eigen::Map<const Eigen::VectorXd> flat(wu.data(), 3 * grid_.size());
  return fields_.leftCols(count).transpose() * flat;
}

Eigen::MatrixXd TangentBasis::gram() const {
  Eigen::VectorXd w3(3 * grid_.size());
  for (int k = 0; k < grid_.size(); ++k) w3.segment<3>(3 * k).setConstant(grid_.weights()[k]);
  return fields_.transpose() * w3.asDiagonal() * fields_;
}

}  // namespace atlas::basis

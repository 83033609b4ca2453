#include "atlas/basis/tangent_transform.h"

#include <cmath>
#include <string>

#include "atlas/basis/real_sh.h"
#include "atlas/basis/tangent_basis.h"
#include "atlas/core/error.h"

namespace atlas::basis {

TangentTransform::TangentTransform(const sphere::Grid& grid, int L) : grid_(grid), L_(L) {
  ATLAS_REQUIRE(L >= 1 && L <= 100, "TangentTransform: degree must be in [1, 100], got " + std::to_string(L));
  const int nt = grid.n_theta(), np = grid.n_phi();
  cos_.resize(L + 1, np);
  sin_.resize(L + 1, np);
  for (int m = 0; m <= L; ++m)
    for (int j = 0; j < np; ++j) {
      cos_(m, j) = std::cos(m * grid.phi(j));
      sin_(m, j) = std::sin(m * grid.phi(j));
    }
  const int nlm = (L + 1) * (L + 2) / 2;
  P_.resize(nt, nlm);
  dP_.resize(nt, nlm);
  Q_.resize(nt, nlm);
  for (int i = 0; i < nt; ++i) {
    const LegendreTable t = legendre(L, grid.theta(i));
    P_.row(i) = t.P.transpose();
    dP_.row(i) = t.dP.transpose();
    Q_.row(i) = t.Q.transpose();
  }
}

Eigen::VectorXd TangentTransform::analyse(const Eigen::VectorXd& ut, const Eigen::VectorXd& up, const Eigen::VectorXd* h,
                                          int L) const {
  ATLAS_REQUIRE(L >= 1 && L <= L_, "TangentTransform::analyse: degree out of range");
  const int nt = grid_.n_theta(), np = grid_.n_phi();
  ATLAS_REQUIRE(ut.size() == grid_.size() && up.size() == grid_.size() && (!h || h->size() == grid_.size()),
                "TangentTransform::analyse: field sizes do not match the grid");
  // Fourier sums per ring: F(i, m, k) for k in {ut cos, ut sin, up cos, up sin, h cos, h sin}
  const int nm = L + 1;
  Eigen::MatrixXd F(nt, 6 * nm);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    const double* a = ut.data() + i * np;
    const double* b = up.data() + i * np;
    const double* c = h ? h->data() + i * np : nullptr;
    for (int m = 0; m < nm; ++m) {
      double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0;
      const double* cm = cos_.data();  // column-major (L+1) x np: element (m, j) at m + j*(L_+1)
      const double* sm = sin_.data();
      const int stride = L_ + 1;
      for (int j = 0; j < np; ++j) {
        const double co = cm[m + j * stride], si = sm[m + j * stride];
        s0 += a[j] * co;
        s1 += a[j] * si;
        s2 += b[j] * co;
        s3 += b[j] * si;
        if (c) {
          s4 += c[j] * co;
          s5 += c[j] * si;
        }
      }
      const double w = grid_.ring_weight(i);
      F(i, 6 * m + 0) = w * s0;
      F(i, 6 * m + 1) = w * s1;
      F(i, 6 * m + 2) = w * s2;
      F(i, 6 * m + 3) = w * s3;
      F(i, 6 * m + 4) = w * s4;
      F(i, 6 * m + 5) = w * s5;
    }
  }
  const double r2 = std::sqrt(2.0);
  Eigen::VectorXd out(tangent_basis_size(L));
  for (int l = 1; l <= L; ++l) {
    const double ll = std::sqrt(double(l) * (l + 1)), inv = 1.0 / ll;
    for (int m = 0; m <= l; ++m) {
      const int a = LegendreTable::at(l, m);
      double A = 0, B = 0, C = 0, D = 0, Hc = 0, Hs = 0;  // ring sums in fixed order
      double Aq = 0, Bq = 0, Cq = 0, Dq = 0;
      for (int i = 0; i < nt; ++i) {
        const double dp = dP_(i, a), p = P_(i, a), q = Q_(i, a);
        A += dp * F(i, 6 * m + 0);
        B += dp * F(i, 6 * m + 1);
        C += dp * F(i, 6 * m + 2);
        D += dp * F(i, 6 * m + 3);
        Aq += q * F(i, 6 * m + 0);
        Bq += q * F(i, 6 * m + 1);
        Cq += q * F(i, 6 * m + 2);
        Dq += q * F(i, 6 * m + 3);
        Hc += p * F(i, 6 * m + 4);
        Hs += p * F(i, 6 * m + 5);
      }
      if (m == 0) {
        out[field_number(l, 0, FieldKind::Gradient)] = inv * A - ll * Hc;
        out[field_number(l, 0, FieldKind::Curl)] = inv * C;
      } else {
        out[field_number(l, m, FieldKind::Gradient)] = r2 * (inv * (A - m * Dq) - ll * Hc);
        out[field_number(l, -m, FieldKind::Gradient)] = r2 * (inv * (B + m * Cq) - ll * Hs);
        out[field_number(l, m, FieldKind::Curl)] = r2 * inv * (m * Bq + C);
        out[field_number(l, -m, FieldKind::Curl)] = r2 * inv * (-m * Aq + D);
      }
    }
  }
  return out;
}

void TangentTransform::synthesise(const Eigen::VectorXd& a, int L, Eigen::VectorXd& vt, Eigen::VectorXd& vp) const {
  ATLAS_REQUIRE(L >= 1 && L <= L_, "TangentTransform::synthesise: degree out of range");
  ATLAS_REQUIRE(a.size() == tangent_basis_size(L), "TangentTransform::synthesise: coefficient count does not match L");
  const int nt = grid_.n_theta(), np = grid_.n_phi(), nm = L + 1;
  const double r2 = std::sqrt(2.0);
  vt.resize(grid_.size());
  vp.resize(grid_.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    // per order m: cos and sin coefficients of v_theta and v_phi on this ring
    double ct[101], st[101], cp[101], sp[101];
    for (int m = 0; m < nm; ++m) ct[m] = st[m] = cp[m] = sp[m] = 0;
    for (int l = 1; l <= L; ++l) {
      const double inv = 1.0 / std::sqrt(double(l) * (l + 1));
      {
        const double dp = dP_(i, LegendreTable::at(l, 0));
        ct[0] += inv * a[field_number(l, 0, FieldKind::Gradient)] * dp;
        cp[0] += inv * a[field_number(l, 0, FieldKind::Curl)] * dp;
      }
      for (int m = 1; m <= l; ++m) {
        const int t = LegendreTable::at(l, m);
        const double dp = dP_(i, t) * r2 * inv, mq = m * Q_(i, t) * r2 * inv;
        const double gp = a[field_number(l, m, FieldKind::Gradient)], gm = a[field_number(l, -m, FieldKind::Gradient)];
        const double cpv = a[field_number(l, m, FieldKind::Curl)], cm = a[field_number(l, -m, FieldKind::Curl)];
        ct[m] += gp * dp - cm * mq;
        st[m] += cpv * mq + gm * dp;
        cp[m] += cpv * dp + gm * mq;
        sp[m] += -gp * mq + cm * dp;
      }
    }
    const int stride = L_ + 1;
    for (int j = 0; j < np; ++j) {
      double x = 0, y = 0;
      for (int m = 0; m < nm; ++m) {
        const double co = cos_.data()[m + j * stride], si = sin_.data()[m + j * stride];
        x += ct[m] * co + st[m] * si;
        y += cp[m] * co + sp[m] * si;
      }
      vt[i * np + j] = x;
      vp[i * np + j] = y;
    }
  }
}

Eigen::MatrixXd TangentTransform::analyse_scalar(const Eigen::MatrixXd& U, int L) const {
  ATLAS_REQUIRE(L >= 0 && L <= L_, "TangentTransform::analyse_scalar: degree out of range");
  ATLAS_REQUIRE(U.rows() == grid_.size(), "TangentTransform::analyse_scalar: field size does not match the grid");
  const int nt = grid_.n_theta(), np = grid_.n_phi(), nm = L + 1, stride = L_ + 1;
  const Eigen::Index nc = U.cols();
  // per ring and column: weighted cos/sin sums, F(i, (c * nm + m) * 2 + {0, 1})
  Eigen::MatrixXd F(nt, nc * nm * 2);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i)
    for (Eigen::Index c = 0; c < nc; ++c) {
      const double* u = U.col(c).data() + i * np;
      for (int m = 0; m < nm; ++m) {
        double sc = 0, ss = 0;
        for (int j = 0; j < np; ++j) {
          sc += u[j] * cos_.data()[m + j * stride];
          ss += u[j] * sin_.data()[m + j * stride];
        }
        F(i, (c * nm + m) * 2) = grid_.ring_weight(i) * sc;
        F(i, (c * nm + m) * 2 + 1) = grid_.ring_weight(i) * ss;
      }
    }
  const double r2 = std::sqrt(2.0);
  Eigen::MatrixXd out(sh_count(L), nc);
  for (Eigen::Index c = 0; c < nc; ++c)
    for (int l = 0; l <= L; ++l)
      for (int m = 0; m <= l; ++m) {
        const int a = LegendreTable::at(l, m);
        double A = 0, B = 0;
        for (int i = 0; i < nt; ++i) {
          A += P_(i, a) * F(i, (c * nm + m) * 2);
          B += P_(i, a) * F(i, (c * nm + m) * 2 + 1);
        }
        if (m == 0) {
          out(sh_index(l, 0), c) = A;
        } else {
          out(sh_index(l, m), c) = r2 * A;
          out(sh_index(l, -m), c) = r2 * B;
        }
      }
  return out;
}

Eigen::MatrixXd TangentTransform::synthesise_scalar(const Eigen::MatrixXd& C, int L) const {
  ATLAS_REQUIRE(L >= 0 && L <= L_, "TangentTransform::synthesise_scalar: degree out of range");
  ATLAS_REQUIRE(C.rows() == sh_count(L), "TangentTransform::synthesise_scalar: coefficient count does not match L");
  const int nt = grid_.n_theta(), np = grid_.n_phi(), nm = L + 1, stride = L_ + 1;
  const double r2 = std::sqrt(2.0);
  Eigen::MatrixXd out(grid_.size(), C.cols());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i)
    for (Eigen::Index c = 0; c < C.cols(); ++c) {
      double ac[101], as[101];
      for (int m = 0; m < nm; ++m) ac[m] = as[m] = 0;
      for (int l = 0; l <= L; ++l) {
        ac[0] += C(sh_index(l, 0), c) * P_(i, LegendreTable::at(l, 0));
        for (int m = 1; m <= l; ++m) {
          const double p = r2 * P_(i, LegendreTable::at(l, m));
          ac[m] += C(sh_index(l, m), c) * p;
          as[m] += C(sh_index(l, -m), c) * p;
        }
      }
      for (int j = 0; j < np; ++j) {
        double v = 0;
        for (int m = 0; m < nm; ++m) v += ac[m] * cos_.data()[m + j * stride] + as[m] * sin_.data()[m + j * stride];
        out(i * np + j, c) = v;
      }
    }
  return out;
}

}  // namespace atlas::basis

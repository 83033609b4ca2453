#include "atlas/basis/tangent_transform.h"

#include <cmath>
#include <string>

#include "atlas/basis/real_sh.h"
#include "atlas/basis/tangent_basis.h"
#include "atlas/core/error.h"
#include "ring_sums.h"

namespace atlas::basis {
namespace {

// The analyses' azimuthal sums (ring_sums.h) read the interleaved (cos, sin) table in blocks of
// rows; the table's rows are padded with zeros to a whole number of blocks.
constexpr int kCsBlock = detail::kFourierBlock;
static_assert(kCsBlock % 2 == 0, "a block holds whole (cos, sin) pairs");
constexpr int kMaxRows = (2 * 101 + kCsBlock - 1) / kCsBlock * kCsBlock;  // degree 100
int cs_rows(int L) { return (2 * (L + 1) + kCsBlock - 1) / kCsBlock * kCsBlock; }

}  // namespace

TangentTransform::TangentTransform(const sphere::Grid& grid, int L) : grid_(grid), L_(L) {
  ATLAS_REQUIRE(L >= 1 && L <= 100, "TangentTransform: degree must be in [1, 100], got " + std::to_string(L));
  const int nt = grid.n_theta(), np = grid.n_phi();
  cos_t_.resize(np, L + 1);
  sin_t_.resize(np, L + 1);
  cs_ = Eigen::MatrixXd::Zero(cs_rows(L), np);
  for (int m = 0; m <= L; ++m)
    for (int j = 0; j < np; ++j) {
      cs_(2 * m, j) = cos_t_(j, m) = std::cos(m * grid.phi(j));
      cs_(2 * m + 1, j) = sin_t_(j, m) = std::sin(m * grid.phi(j));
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
  // Fourier sums per ring: F(i, m, k) for k in {ut cos, ut sin, up cos, up sin, h cos, h sin}.
  // Each sum runs over j in order (ring_fourier_sums), so the numbers are those of a plain loop
  // over j per m.
  const int nm = L + 1, stride = static_cast<int>(cs_.rows()), rows = cs_rows(L);
  Eigen::MatrixXd F(nt, 6 * nm);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i) {
    double sa[kMaxRows], sb[kMaxRows], sc[kMaxRows] = {};  // (cos m, sin m) pairs of ut, up, h
    detail::ring_fourier_sums(np, rows, stride, cs_.data(), ut.data() + i * np, sa);
    detail::ring_fourier_sums(np, rows, stride, cs_.data(), up.data() + i * np, sb);
    if (h) detail::ring_fourier_sums(np, rows, stride, cs_.data(), h->data() + i * np, sc);
    const double w = grid_.ring_weight(i);
    for (int m = 0; m < nm; ++m) {
      F(i, 6 * m + 0) = w * sa[2 * m];
      F(i, 6 * m + 1) = w * sa[2 * m + 1];
      F(i, 6 * m + 2) = w * sb[2 * m];
      F(i, 6 * m + 3) = w * sb[2 * m + 1];
      F(i, 6 * m + 4) = w * sc[2 * m];
      F(i, 6 * m + 5) = w * sc[2 * m + 1];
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
    // v(j) = sum over m in order of (c cos + s sin) (ring_synthesis): the same sums in the same
    // order per node
    detail::ring_synthesis(np, nm, cos_t_.data(), sin_t_.data(), ct, st, vt.data() + i * np);
    detail::ring_synthesis(np, nm, cos_t_.data(), sin_t_.data(), cp, sp, vp.data() + i * np);
  }
}

Eigen::MatrixXd TangentTransform::analyse_scalar(const Eigen::MatrixXd& U, int L) const {
  ATLAS_REQUIRE(L >= 0 && L <= L_, "TangentTransform::analyse_scalar: degree out of range");
  ATLAS_REQUIRE(U.rows() == grid_.size(), "TangentTransform::analyse_scalar: field size does not match the grid");
  const int nt = grid_.n_theta(), np = grid_.n_phi(), nm = L + 1;
  const Eigen::Index nc = U.cols();
  // per ring and column: weighted cos/sin sums, F(i, (c * nm + m) * 2 + {0, 1})
  Eigen::MatrixXd F(nt, nc * nm * 2);
  // the sums over j in order (ring_fourier_sums, as in analyse)
  const int stride = static_cast<int>(cs_.rows()), rows = cs_rows(L);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nt; ++i)
    for (Eigen::Index c = 0; c < nc; ++c) {
      double acc[kMaxRows];
      detail::ring_fourier_sums(np, rows, stride, cs_.data(), U.col(c).data() + i * np, acc);
      for (int m = 0; m < nm; ++m) {
        F(i, (c * nm + m) * 2) = grid_.ring_weight(i) * acc[2 * m];
        F(i, (c * nm + m) * 2 + 1) = grid_.ring_weight(i) * acc[2 * m + 1];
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
  const int nt = grid_.n_theta(), np = grid_.n_phi(), nm = L + 1;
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
      // the sums over m in order per node (ring_synthesis, as in synthesise)
      detail::ring_synthesis(np, nm, cos_t_.data(), sin_t_.data(), ac, as, out.col(c).data() + i * np);
    }
  return out;
}

}  // namespace atlas::basis

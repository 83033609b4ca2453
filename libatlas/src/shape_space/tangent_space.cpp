#include "atlas/shape_space/tangent_space.h"

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/sphere/grid_ops.h"
#include "field_space.h"

namespace atlas::shape_space {

struct PreShape::TangentData {
  Points g[4];        // L2 (grid-weighted) gradients of c_x, c_y, c_z and A at mu
  Points normal[4];   // their metric gradients, in the span of the field space (Galerkin)
  Eigen::Matrix4d BN_inv;  // inverse of <g_i, normal_j>
};

namespace {
// Harmonic degree of the space the metric gradients are computed in (with mu itself, the
// scaling direction): the degree of path straightening's offsets.
constexpr int kNormalDegree = 8;

Eigen::Vector4d apply_constraints(const PreShape::TangentData& t, const sphere::Grid& g, const Points& v) {
  Eigen::Vector4d out;
  for (int i = 0; i < 4; ++i) out[i] = sphere::inner(g, t.g[i], v);
  return out;
}
}  // namespace

const PreShape::TangentData& PreShape::tangent_data() const {
  std::call_once(s_->tangent_once, [this] {
    const ThreadBudget budget;
    auto t = std::make_shared<TangentData>();
    const sphere::Grid& g = *s_->grid;
    const qmap::QDerivative D(g, s_->f);
    // c(f) = sum w |a| f / A and A(f) = sum w |a|: at c = 0, A = 1,
    //   dc_d[v] = sum w (d|a|[v] f_d + |a| v_d),  dA[v] = sum w d|a|[v]
    for (int d = 0; d < 3; ++d) {
      t->g[d] = D.area_factor_adjoint(s_->f.col(d));
      t->g[d].col(d) += D.area_factor();
    }
    t->g[3] = D.area_factor_adjoint(Eigen::VectorXd::Ones(g.size()));
    // metric gradients N_i = G^-1 g_i by Galerkin in H = span{Y_lm e_d (l <= 8), mu}:
    // N_i = B y_i with (B^T G B) y_i = B^T g_i. The full-space solve is ill-conditioned
    // (G ranges from min |a| to ~1/h^2); H holds the translations (l = 0) and the scaling (mu).
    const detail::FieldSpace H(g, kNormalDegree, {s_->f});
    const Eigen::MatrixXd K = H.metric_gram(D);
    Eigen::MatrixXd rhs(H.size(), 4);
    for (int i = 0; i < 4; ++i) rhs.col(i) = H.analyse(t->g[i]);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(K);
    if (ldlt.info() != Eigen::Success) throw NumericalError("project_tangent: the metric is degenerate at this surface");
    const Eigen::MatrixXd Yc = ldlt.solve(rhs);
    Eigen::Matrix4d BN;
    for (int j = 0; j < 4; ++j) t->normal[j] = H.synthesise(Yc.col(j));
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) BN(i, j) = sphere::inner(g, t->g[i], t->normal[j]);
    const Eigen::FullPivLU<Eigen::Matrix4d> lu(BN);
    if (!lu.isInvertible()) throw NumericalError("project_tangent: the pre-shape constraints are degenerate at this surface");
    t->BN_inv = lu.inverse();
    s_->tangent = std::move(t);
  });
  return *s_->tangent;
}

Points push_forward(const PreShape& mu, const Points& v) {
  ATLAS_REQUIRE(v.rows() == mu.grid().size(), "push_forward: the tangent vector does not match the grid");
  return qmap::dq(mu.grid(), mu.surface(), v);
}

double inner(const PreShape& mu, const Points& v, const Points& w) {
  ATLAS_REQUIRE(w.rows() == mu.grid().size(), "inner: the tangent vector does not match the grid");
  return sphere::inner(mu.grid(), push_forward(mu, v), push_forward(mu, w));
}

double norm(const PreShape& mu, const Points& v) { return sphere::norm(mu.grid(), push_forward(mu, v)); }

Eigen::MatrixXd gram(const PreShape& mu, const std::vector<Points>& v) {
  const qmap::QDerivative D(mu.grid(), mu.surface());
  std::vector<Points> w(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    ATLAS_REQUIRE(v[i].rows() == mu.grid().size(), "gram: a tangent vector does not match the grid");
    w[i] = D.apply(v[i]);
  }
  const int n = static_cast<int>(v.size());
  Eigen::MatrixXd G(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) G(i, j) = G(j, i) = sphere::inner(mu.grid(), w[i], w[j]);
  return G;
}

Eigen::Vector4d constraint_derivative(const PreShape& mu, const Points& v) {
  ATLAS_REQUIRE(v.rows() == mu.grid().size(), "constraint_derivative: the tangent vector does not match the grid");
  const sphere::Grid& g = mu.grid();
  const qmap::QDerivative D(g, mu.surface());
  const Eigen::VectorXd da = D.area_factor_derivative(v);
  Eigen::Vector4d out;
  for (int d = 0; d < 3; ++d)
    out[d] = sphere::integrate(g, da.cwiseProduct(mu.surface().col(d)) + D.area_factor().cwiseProduct(v.col(d)));
  out[3] = sphere::integrate(g, da);
  return out;
}

Points project_tangent(const PreShape& mu, const Points& v) {
  ATLAS_REQUIRE(v.rows() == mu.grid().size(), "project_tangent: the tangent vector does not match the grid");
  const PreShape::TangentData& t = mu.tangent_data();
  const Eigen::Vector4d alpha = t.BN_inv * apply_constraints(t, mu.grid(), v);
  Points out = v;
  for (int i = 0; i < 4; ++i) out -= alpha[i] * t.normal[i];
  return out;
}

}  // namespace atlas::shape_space

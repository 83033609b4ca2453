// Orientation vote of landmark configurations (see orientation_vote.h).
#include "atlas/landmarks/orientation_vote.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "atlas/core/error.h"

namespace atlas::landmarks {
namespace {

// Per-vertex gradients of piecewise-linear fields (the area-weighted mean of the incident faces'
// gradients) and area-weighted vertex normals: gradients[k] is #V x 3 for field k.
struct FieldGradients {
  std::vector<Points> gradients;
  Points normals;
};

FieldGradients field_gradients(const mesh::TriMesh& m, const Eigen::MatrixXd& fields) {
  const Eigen::Index nv = m.V.rows();
  FieldGradients r;
  r.gradients.assign(static_cast<size_t>(fields.cols()), Points::Zero(nv, 3));
  r.normals = Points::Zero(nv, 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int v[3] = {m.F(f, 0), m.F(f, 1), m.F(f, 2)};
    const Vec3 p0 = m.V.row(v[0]).transpose(), p1 = m.V.row(v[1]).transpose(), p2 = m.V.row(v[2]).transpose();
    const Vec3 N = (p1 - p0).cross(p2 - p0);  // twice the area along the normal
    const double a2 = N.norm();
    if (!(a2 > 0)) continue;
    const Vec3 n = N / a2;
    // the gradient of the hat function of a vertex is n x (opposite edge) / (2 area)
    const Vec3 h0 = n.cross(p2 - p1) / a2, h1 = n.cross(p0 - p2) / a2, h2 = n.cross(p1 - p0) / a2;
    for (size_t k = 0; k < r.gradients.size(); ++k) {
      const auto col = static_cast<Eigen::Index>(k);
      const Vec3 g = fields(v[0], col) * h0 + fields(v[1], col) * h1 + fields(v[2], col) * h2;
      for (int c = 0; c < 3; ++c) r.gradients[k].row(v[c]) += (0.5 * a2) * g.transpose();
    }
    for (int c = 0; c < 3; ++c) r.normals.row(v[c]) += N.transpose();
  }
  return r;
}

// sin of the angle from grad d_i to grad d_j about the normal at vertex x (0 where undefined)
double turning_sine(const FieldGradients& g, size_t i, size_t j, Eigen::Index x) {
  const Vec3 gi = g.gradients[i].row(x).transpose(), gj = g.gradients[j].row(x).transpose();
  const Vec3 n = g.normals.row(x).transpose();
  const double s = gi.norm() * gj.norm() * n.norm();
  return s > 0 ? gi.cross(gj).dot(n) / s : 0.0;
}

}  // namespace

std::vector<double> orientation_votes(const mesh::TriMesh& a, const Eigen::MatrixXd& a_fields, const Eigen::MatrixXd& a_signature,
                                      const std::vector<int>& a_samples, const mesh::TriMesh& b, const Eigen::MatrixXd& b_fields,
                                      const Eigen::MatrixXd& b_signature, const std::vector<std::vector<int>>& columns,
                                      const OrientationVoteOptions& opts) {
  const Eigen::Index na = a.V.rows(), nb = b.V.rows(), n = a_fields.cols(), m = b_fields.cols();
  const Eigen::Index T = a_signature.cols();
  if (n < 2) throw InvalidArgument("orientation_votes: " + std::to_string(n) + " fields; at least 2 are needed");
  if (a_fields.rows() != na || a_signature.rows() != na)
    throw InvalidArgument("orientation_votes: A's fields and signature need one row per vertex of A");
  if (b_fields.rows() != nb || b_signature.rows() != nb || b_signature.cols() != T)
    throw InvalidArgument("orientation_votes: B's fields and signature need one row per vertex of B, and the same signature columns as A");
  if (!(opts.min_sine >= 0 && opts.min_sine < 1) || !(opts.signature_weight >= 0))
    throw InvalidArgument("orientation_votes: min_sine must be in [0, 1) and signature_weight >= 0");
  for (int s : a_samples)
    if (s < 0 || s >= na) throw InvalidArgument("orientation_votes: sample vertex " + std::to_string(s) + " out of range");
  for (const auto& c : columns) {
    if (static_cast<Eigen::Index>(c.size()) != n)
      throw InvalidArgument("orientation_votes: a configuration needs one column per field of A");
    for (int k : c)
      if (k < 0 || k >= m) throw InvalidArgument("orientation_votes: column " + std::to_string(k) + " out of range");
  }

  const FieldGradients ga = field_gradients(a, a_fields), gb = field_gradients(b, b_fields);
  // each sample's pair of fields (the most transversal gradients) and its turning sense on A
  struct Sample {
    int vertex, i, j;
    double sign;
  };
  std::vector<Sample> samples;
  for (int p : a_samples) {
    Sample s{p, -1, -1, 0};
    double best = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = i + 1; j < n; ++j) {
        const double t = turning_sine(ga, static_cast<size_t>(i), static_cast<size_t>(j), p);
        if (std::abs(t) > best) best = std::abs(t), s.i = static_cast<int>(i), s.j = static_cast<int>(j), s.sign = t > 0 ? 1 : -1;
      }
    if (best >= opts.min_sine) samples.push_back(s);
  }
  const double sw = std::sqrt(opts.signature_weight);
  const Eigen::Index dims = n + T;
  std::vector<double> votes;
  for (const auto& cols : columns) {
    // B's descriptors in this configuration's order, one row per vertex
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> desc(nb, dims);
    for (Eigen::Index j = 0; j < n; ++j) desc.col(j) = b_fields.col(cols[static_cast<size_t>(j)]);
    desc.rightCols(T) = sw * b_signature;
    // B's turning sense for every pair of fields some sample uses
    std::vector<std::vector<signed char>> sense(static_cast<size_t>(n * n));
    for (const Sample& s : samples) {
      auto& t = sense[static_cast<size_t>(s.i * n + s.j)];
      if (!t.empty()) continue;
      t.resize(static_cast<size_t>(nb));
      for (Eigen::Index v = 0; v < nb; ++v) {
        const double x = turning_sine(gb, static_cast<size_t>(cols[static_cast<size_t>(s.i)]),
                                      static_cast<size_t>(cols[static_cast<size_t>(s.j)]), v);
        t[static_cast<size_t>(v)] = static_cast<signed char>(x > 0 ? 1 : (x < 0 ? -1 : 0));
      }
    }
    std::vector<double> vote(samples.size(), 0.0);
#pragma omp parallel for schedule(dynamic, 8)
    for (long k = 0; k < static_cast<long>(samples.size()); ++k) {
      const Sample& s = samples[static_cast<size_t>(k)];
      Eigen::VectorXd q(dims);
      q.head(n) = a_fields.row(s.vertex).transpose();
      q.tail(T) = sw * a_signature.row(s.vertex).transpose();
      const auto& t = sense[static_cast<size_t>(s.i * n + s.j)];
      double same = std::numeric_limits<double>::infinity(), opp = same;
      for (Eigen::Index v = 0; v < nb; ++v) {
        const signed char sv = t[static_cast<size_t>(v)];
        if (sv == 0) continue;
        const double bound = sv == s.sign ? same : opp;
        const double* row = desc.data() + v * dims;
        double c = 0;
        for (Eigen::Index d = 0; d < dims && c < bound; ++d) {
          const double e = q[d] - row[d];
          c += e * e;
        }
        if (c < bound) (sv == s.sign ? same : opp) = c;
      }
      if (std::isfinite(same) && std::isfinite(opp) && same + opp > 0) vote[static_cast<size_t>(k)] = (opp - same) / (opp + same);
    }
    double sum = 0;
    for (double v : vote) sum += v;  // in sample order: the same whatever the thread count
    votes.push_back(samples.empty() ? 0.0 : sum / static_cast<double>(samples.size()));
  }
  return votes;
}

}  // namespace atlas::landmarks

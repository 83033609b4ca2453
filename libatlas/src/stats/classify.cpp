#include "atlas/stats/classify.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "atlas/core/error.h"

namespace atlas::stats {
namespace {

// The vote among the k nearest of `order` (indices sorted by distance); labels as class indices.
int vote(const std::vector<int>& order, const std::vector<int>& cls, const Eigen::VectorXd& d, int k, int classes) {
  std::vector<int> votes(static_cast<size_t>(classes), 0);
  std::vector<double> near(static_cast<size_t>(classes), 0.0);
  for (int r = 0; r < k && r < static_cast<int>(order.size()); ++r) {
    const int i = order[static_cast<size_t>(r)];
    ++votes[static_cast<size_t>(cls[static_cast<size_t>(i)])];
    near[static_cast<size_t>(cls[static_cast<size_t>(i)])] += d[i];
  }
  int best = 0;
  for (int c = 1; c < classes; ++c)
    if (votes[static_cast<size_t>(c)] > votes[static_cast<size_t>(best)] ||
        (votes[static_cast<size_t>(c)] == votes[static_cast<size_t>(best)] && near[static_cast<size_t>(c)] < near[static_cast<size_t>(best)]))
      best = c;
  return best;
}

// The distinct labels, sorted, and each label's index among them.
std::vector<std::string> distinct(std::vector<std::string> labels) {
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  return labels;
}
int index_of(const std::vector<std::string>& classes, const std::string& label) {
  return static_cast<int>(std::lower_bound(classes.begin(), classes.end(), label) - classes.begin());
}

// Confusion, accuracy and per-class accuracy from the true and predicted class indices.
void tally(LooResult& r, const std::vector<int>& cls) {
  const int C = static_cast<int>(r.classes.size()), n = static_cast<int>(cls.size());
  r.confusion = Eigen::MatrixXi::Zero(C, C);
  int right = 0;
  for (int i = 0; i < n; ++i) {
    ++r.confusion(cls[static_cast<size_t>(i)], r.predicted[static_cast<size_t>(i)]);
    right += r.predicted[static_cast<size_t>(i)] == cls[static_cast<size_t>(i)];
  }
  r.accuracy = n ? static_cast<double>(right) / n : 0.0;
  r.class_accuracy.resize(C);
  for (int c = 0; c < C; ++c) {
    const int total = r.confusion.row(c).sum();
    r.class_accuracy[c] = total ? static_cast<double>(r.confusion(c, c)) / total : 0.0;
  }
}

std::vector<int> sorted_by(const Eigen::VectorXd& d, const std::vector<int>& candidates) {
  std::vector<int> order = candidates;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return d[a] < d[b]; });
  return order;
}

}  // namespace

LooResult knn_leave_one_out(const Eigen::MatrixXd& D, const std::vector<std::string>& labels, int k) {
  const int n = static_cast<int>(labels.size());
  ATLAS_REQUIRE(D.rows() == n && D.cols() == n, "knn_leave_one_out: the matrix does not match the labels");
  ATLAS_REQUIRE(n >= 2 && k >= 1, "knn_leave_one_out: needs 2 shapes and k >= 1");
  ATLAS_REQUIRE(D.allFinite(), "knn_leave_one_out: non-finite distances");
  LooResult r;
  r.classes = distinct(labels);
  const int C = static_cast<int>(r.classes.size());
  std::vector<int> cls(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) cls[static_cast<size_t>(i)] = index_of(r.classes, labels[static_cast<size_t>(i)]);
  for (int i = 0; i < n; ++i) {
    std::vector<int> others;
    for (int j = 0; j < n; ++j)
      if (j != i) others.push_back(j);
    const Eigen::VectorXd d = D.row(i).transpose();
    r.predicted.push_back(vote(sorted_by(d, others), cls, d, k, C));
  }
  tally(r, cls);
  return r;
}

LooResult nearest_mean(const Eigen::MatrixXd& D, const std::vector<std::string>& labels,
                       const std::vector<std::string>& mean_classes) {
  const int n = static_cast<int>(labels.size()), m = static_cast<int>(mean_classes.size());
  ATLAS_REQUIRE(m >= 1, "nearest_mean: no class means");
  ATLAS_REQUIRE(D.rows() == n && D.cols() == m, "nearest_mean: the matrix is not shapes x means");
  ATLAS_REQUIRE(D.allFinite(), "nearest_mean: non-finite distances");
  ATLAS_REQUIRE(static_cast<int>(distinct(mean_classes).size()) == m, "nearest_mean: two means of one class");
  std::vector<std::string> all = labels;
  all.insert(all.end(), mean_classes.begin(), mean_classes.end());
  LooResult r;
  r.classes = distinct(all);
  std::vector<int> cls(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    cls[static_cast<size_t>(i)] = index_of(r.classes, labels[static_cast<size_t>(i)]);
    Eigen::Index best = 0;
    D.row(i).minCoeff(&best);  // the first of equals
    r.predicted.push_back(index_of(r.classes, mean_classes[static_cast<size_t>(best)]));
  }
  tally(r, cls);
  return r;
}

std::string knn_predict(const Eigen::VectorXd& d, const std::vector<std::string>& labels, int k) {
  const int n = static_cast<int>(labels.size());
  ATLAS_REQUIRE(d.size() == n && n >= 1 && k >= 1, "knn_predict: sizes or k");
  ATLAS_REQUIRE(d.allFinite(), "knn_predict: non-finite distances");
  const std::vector<std::string> classes = distinct(labels);
  std::vector<int> cls(static_cast<size_t>(n)), all(static_cast<size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  for (int i = 0; i < n; ++i) cls[static_cast<size_t>(i)] = index_of(classes, labels[static_cast<size_t>(i)]);
  return classes[static_cast<size_t>(vote(sorted_by(d, all), cls, d, k, static_cast<int>(classes.size())))];
}

Eigen::MatrixXd classical_mds(const Eigen::MatrixXd& D, int dims) {
  const Eigen::Index n = D.rows();
  ATLAS_REQUIRE(D.cols() == n && n >= 1 && dims >= 1, "classical_mds: a square matrix and dims >= 1");
  ATLAS_REQUIRE(D.allFinite(), "classical_mds: non-finite distances");
  const Eigen::MatrixXd J = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd::Constant(n, n, 1.0 / n);
  const Eigen::MatrixXd B = -0.5 * J * D.cwiseProduct(D) * J;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (B + B.transpose()));
  if (eig.info() != Eigen::Success) throw NumericalError("classical_mds: the eigensolver failed");
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, dims);
  // An eigenvalue within the solver's round-off of 0 (about u n of the largest; 64 times that
  // here) is 0: the constant vector, which centring puts in the null space, and a flat
  // configuration's missing dimensions would otherwise get coordinates of about 1e-10.
  const double round_off = 64.0 * static_cast<double>(n) * std::numeric_limits<double>::epsilon() *
                           eig.eigenvalues().cwiseAbs().maxCoeff();
  for (int c = 0; c < dims && c < n; ++c) {
    const Eigen::Index col = n - 1 - c;  // eigenvalues ascending
    const double lambda = eig.eigenvalues()[col];
    if (!(lambda > round_off)) continue;
    Eigen::VectorXd v = eig.eigenvectors().col(col);
    Eigen::Index imax;
    v.cwiseAbs().maxCoeff(&imax);
    if (v[imax] < 0) v = -v;
    X.col(c) = std::sqrt(lambda) * v;
  }
  return X;
}

}  // namespace atlas::stats

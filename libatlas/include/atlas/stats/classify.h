#pragma once
/// Classification from a distance matrix: k-nearest-neighbour votes and the leave-one-out
/// estimate of their accuracy, with the confusion matrix. Pure functions of distances and labels
/// (the pipeline computes the distances, stats/ never reads a file).
///
/// Votes: the k nearest labelled shapes (ties in distance broken by index: deterministic); the
/// class with most votes wins, a tie between classes goes to the class whose voters are closer in
/// sum (then to the smaller class index). Cost: O(n^2 log n) for the leave-one-out.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace atlas::stats {

struct LooResult {
  std::vector<std::string> classes;  ///< the distinct labels, sorted
  Eigen::MatrixXi confusion;         ///< classes x classes: row = true class, column = predicted
  std::vector<int> predicted;        ///< per shape: index into classes
  double accuracy = 0;               ///< fraction predicted right
  Eigen::VectorXd class_accuracy;    ///< per class
};

/// Leave-one-out k-NN: each shape is predicted from the others. @param D  n x n distances
/// (symmetric, zero diagonal), labels  n class labels. @throws InvalidArgument (sizes, k < 1,
/// fewer than 2 shapes, non-finite distances).
LooResult knn_leave_one_out(const Eigen::MatrixXd& D, const std::vector<std::string>& labels, int k);

/// The predicted class of a new shape from its distances d (n) to labelled shapes. @throws
/// InvalidArgument.
std::string knn_predict(const Eigen::VectorXd& d, const std::vector<std::string>& labels, int k);

/// Nearest class mean: each shape is given the class whose mean is nearest. @param D  n x m
/// distances of the n shapes to m class means, labels  the n shapes' classes, mean_classes  the
/// class of each mean (distinct). A tie goes to the first mean. The result's classes are the
/// union of both label sets, sorted. Resubstitution, not leave-one-out: a shape is part of its
/// own class's mean (recomputing a mean without it costs a Karcher mean per shape).
/// @throws InvalidArgument (sizes, no means, duplicate mean classes, non-finite distances).
LooResult nearest_mean(const Eigen::MatrixXd& D, const std::vector<std::string>& labels,
                       const std::vector<std::string>& mean_classes);

/// Classical multidimensional scaling: n points in `dims` dimensions whose Euclidean distances
/// approximate D (exactly when D is Euclidean of that dimension): double-centred -D^2 / 2,
/// its top eigenvectors scaled by sqrt(eigenvalue) (negative eigenvalues, and those within
/// round-off of 0, 64 n u of the largest, give 0: n points span at most n - 1). Each column's
/// sign is fixed (its largest |entry| positive). Returns n x dims. @throws InvalidArgument.
Eigen::MatrixXd classical_mds(const Eigen::MatrixXd& D, int dims);

}  // namespace atlas::stats

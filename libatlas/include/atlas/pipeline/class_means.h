#pragma once
/// Distances of an atlas's labelled shapes to its stored class means, for nearest-class-mean
/// classification (stats::nearest_mean).
///
/// A stored mean (`atlas mean`, /means/NAME) is the mean of class L when every shape it was
/// computed from carries the label L; of several means of one class, the one over the most shapes
/// is used (then the one stored first). Each distance is shape_space::shape_distance between the
/// mean and the shape (symmetric registration by default), the same function for members and
/// non-members, computed in parallel over the pairs (deterministic). Not stored. Cost: shapes x
/// classes distances (about 1.5 s each on the default grid, 2 threads).
#include <functional>
#include <string>
#include <vector>

#include "atlas/shape_space/pre_shape.h"
#include "atlas/shape_space/shape_distance.h"

namespace atlas::pipeline {

struct ClassMeanDistances {
  std::vector<std::string> ids, labels;  ///< the labelled shapes (in the order given)
  std::vector<std::string> classes;      ///< per class mean: its class
  std::vector<std::string> means;        ///< per class mean: its name in the atlas
  Eigen::MatrixXd d;                     ///< ids x means distances
};

/// The class means among `atlas`'s stored means (class, name), in the order of their classes.
std::vector<std::pair<std::string, std::string>> class_means(const std::string& atlas);

/// Distances of the shapes `ids` (labelled, parameterised) to every class mean; `progress` gets
/// (done, total) after each distance. Empty `classes` when the atlas holds no class mean.
/// @throws IoError (no such shape, an unlabelled shape), AtlasBusy, NumericalError.
ClassMeanDistances class_mean_distances(const std::string& atlas, const std::vector<std::string>& ids,
                                        const shape_space::DistanceOptions& opts = {},
                                        const std::function<void(int, int)>& progress = {});

/// Distances of a shape that is not in the atlas (a query, pipeline/retrieval_workflow.h) to every
/// class mean, by the same function: the result has one row, empty ids and labels. @throws
/// IoError, NumericalError; InvalidArgument when the shape is on another grid.
ClassMeanDistances class_mean_distances(const std::string& atlas, const shape_space::PreShape& shape,
                                        const shape_space::DistanceOptions& opts = {},
                                        const std::function<void(int, int)>& progress = {});

}  // namespace atlas::pipeline

#include "atlas/pipeline/class_means.h"

#include <exception>
#include <map>
#include <memory>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#else
inline int omp_get_thread_num() { return 0; }
#endif

namespace atlas::pipeline {
namespace {
std::vector<std::pair<std::string, std::string>> class_means_of(const io::AtlasReader& r) {
  std::map<std::string, std::pair<std::string, size_t>> best;  // class -> (mean, shape count)
  for (const auto& name : r.mean_names()) {
    const io::MeanRecord m = r.mean(name);
    if (m.shape_ids.empty()) continue;
    const std::string label = r.shape(m.shape_ids.front()).label;
    if (label.empty()) continue;
    bool one_class = true;
    for (const auto& id : m.shape_ids) one_class = one_class && r.shape(id).label == label;
    if (!one_class) continue;
    auto it = best.find(label);
    if (it == best.end() || m.shape_ids.size() > it->second.second) best[label] = {name, m.shape_ids.size()};
  }
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [label, mean] : best) out.emplace_back(label, mean.first);
  return out;
}
}  // namespace

std::vector<std::pair<std::string, std::string>> class_means(const std::string& atlas) {
  return class_means_of(io::AtlasReader(atlas));
}

namespace {
// d(mean c, shape i) for every pair, in parallel over the pairs (deterministic)
Eigen::MatrixXd distances_to_means(const sphere::Grid& grid, const std::vector<shape_space::PreShape>& means,
                                   const std::vector<shape_space::PreShape>& shapes, const shape_space::DistanceOptions& o,
                                   const std::function<void(int, int)>& progress) {
  const int n = static_cast<int>(shapes.size()), m = static_cast<int>(means.size()), total = n * m;
  Eigen::MatrixXd d(n, m);
  std::vector<std::exception_ptr> errors(static_cast<size_t>(total));
  int done = 0;
  ThreadBudget budget;
#pragma omp parallel for schedule(dynamic, 1) num_threads(budget.threads()) if (budget.threads() > 1)
  for (int t = 0; t < total; ++t) {
    const int i = t / m, c = t % m;
    try {
      d(i, c) = shape_space::shape_distance(grid, means[static_cast<size_t>(c)].surface(), shapes[static_cast<size_t>(i)].surface(), o)
                    .distance;
    } catch (...) {
      errors[static_cast<size_t>(t)] = std::current_exception();
    }
#pragma omp critical(class_mean_progress)
    {
      ++done;
      if (progress && omp_get_thread_num() == 0) progress(done, total);
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  if (progress) progress(total, total);
  return d;
}
}  // namespace

ClassMeanDistances class_mean_distances(const std::string& atlas, const std::vector<std::string>& ids,
                                        const shape_space::DistanceOptions& opts, const std::function<void(int, int)>& progress) {
  ClassMeanDistances out;
  out.ids = ids;
  std::vector<shape_space::PreShape> shapes, means;
  std::shared_ptr<const sphere::Grid> grid;
  shape_space::DistanceOptions o = opts;
  {
    const io::AtlasReader r(atlas);
    out.labels = labels_of(r, ids);
    for (size_t i = 0; i < ids.size(); ++i)
      if (out.labels[i].empty()) throw IoError(atlas, "shape " + ids[i] + " has no class label");
    for (const auto& [label, name] : class_means_of(r)) {
      out.classes.push_back(label);
      out.means.push_back(name);
    }
    if (out.means.empty()) return out;
    grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& id : ids) shapes.push_back(load_pre_shape(r, id, grid));
    for (const auto& name : out.means) means.push_back(load_mean(r, name));
    o.landmarks = means.front().landmarks();
  }
  out.d = distances_to_means(*grid, means, shapes, o, progress);
  return out;
}

ClassMeanDistances class_mean_distances(const std::string& atlas, const shape_space::PreShape& shape,
                                        const shape_space::DistanceOptions& opts, const std::function<void(int, int)>& progress) {
  ClassMeanDistances out;
  std::vector<shape_space::PreShape> means;
  shape_space::DistanceOptions o = opts;
  {
    const io::AtlasReader r(atlas);
    ATLAS_REQUIRE(r.grid() == shape.grid(), "class_mean_distances: the shape is not on the atlas's grid");
    for (const auto& [label, name] : class_means_of(r)) {
      out.classes.push_back(label);
      out.means.push_back(name);
    }
    if (out.means.empty()) return out;
    for (const auto& name : out.means) means.push_back(load_mean(r, name));
    o.landmarks = means.front().landmarks();
  }
  out.d = distances_to_means(shape.grid(), means, {shape}, o, progress);
  return out;
}

}  // namespace atlas::pipeline

#include "atlas/pipeline/retrieval_workflow.h"

#include <algorithm>
#include <memory>
#include <optional>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/pipeline/statistics_workflow.h"

namespace atlas::pipeline {

AtlasQuery query_mesh(const std::string& atlas, const std::string& mesh, const std::string& landmarks,
                      const stats::RetrievalOptions& opts, const std::function<void(const stats::RetrievalProgress&)>& progress) {
  AtlasQuery out;
  out.query = mesh;
  std::vector<shape_space::PreShape> shapes;
  std::shared_ptr<const sphere::Grid> grid;
  Points standard;
  {
    const io::AtlasReader r(atlas);
    grid = std::make_shared<const sphere::Grid>(r.grid());
    const auto st = r.standard_landmarks();
    if (!st) throw IoError(atlas, "no standard landmark positions (add a shape with landmarks first)");
    standard = st->positions;
    out.ids = shapes_of_class(r, "");
    out.labels = labels_of(r, out.ids);
    for (const auto& id : out.ids) shapes.push_back(load_pre_shape(r, id, grid));
  }
  const shape_space::PreShape q = mesh_pre_shape(mesh, landmarks, grid, standard);
  stats::RetrievalOptions o = opts;
  o.query_first.clear();  // d(shape, mesh)
  out.result = stats::nearest_shapes(q, shapes, o, progress);
  return out;
}

AtlasQuery query_shape(const std::string& atlas, const std::string& id, const stats::RetrievalOptions& opts,
                       const std::function<void(const stats::RetrievalProgress&)>& progress) {
  AtlasQuery out;
  std::vector<shape_space::PreShape> shapes;
  std::optional<shape_space::PreShape> q;
  stats::RetrievalOptions o = opts;
  o.query_first.clear();
  {
    const io::AtlasReader r(atlas);
    out.query = resolve_shape(r, id);
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    const std::vector<std::string> all = shapes_of_class(r, "");
    const auto at = std::find(all.begin(), all.end(), out.query);
    if (at == all.end()) throw IoError(atlas, "shape " + out.query + " is not parameterised");
    if (all.size() < 2) throw IoError(atlas, "no other parameterised shape to compare " + out.query + " with");
    q = load_pre_shape(r, out.query, grid);
    for (auto it = all.begin(); it != all.end(); ++it) {
      if (it == at) continue;
      out.ids.push_back(*it);
      shapes.push_back(load_pre_shape(r, *it, grid));
      o.query_first.push_back(at < it);  // the earlier shape is f1, as in distances_in_atlas
    }
    out.labels = labels_of(r, out.ids);
  }
  out.result = stats::nearest_shapes(*q, shapes, o, progress);
  return out;
}

}  // namespace atlas::pipeline

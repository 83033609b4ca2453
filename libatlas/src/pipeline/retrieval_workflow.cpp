#include "atlas/pipeline/retrieval_workflow.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/core/sha256.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/class_means.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/stats/classify.h"

namespace atlas::pipeline {
namespace {

// the candidates of a new mesh: every parameterised shape, and what the mesh is prepared with
struct Candidates {
  std::shared_ptr<const sphere::Grid> grid;
  Points standard;
  io::StandardLandmarks layout;
  param::ParamOptions param;  ///< how a query mesh is parameterised (atlas_param_options)
  std::vector<std::string> ids, labels;
  std::vector<shape_space::PreShape> shapes;
};

Candidates load_candidates(const std::string& atlas) {
  Candidates c;
  const io::AtlasReader r(atlas);
  c.grid = std::make_shared<const sphere::Grid>(r.grid());
  const auto st = r.standard_landmarks();
  if (!st) throw IoError(atlas, "no standard landmark positions (add a shape with landmarks first)");
  c.standard = st->positions;
  c.layout = *st;
  c.param = atlas_param_options(r);
  c.ids = shapes_of_class(r, "");
  c.labels = labels_of(r, c.ids);
  for (const auto& id : c.ids) c.shapes.push_back(load_pre_shape(r, id, c.grid));
  return c;
}

// a prepared new mesh against the candidates: d(shape, mesh), the argument order of classify_mesh
stats::RetrievalResult nearest_to_mesh(const Candidates& c, const shape_space::PreShape& q, const stats::RetrievalOptions& opts,
                                       const std::function<void(const stats::RetrievalProgress&)>& progress) {
  stats::RetrievalOptions o = opts;
  o.query_first.clear();
  return stats::nearest_shapes(q, c.shapes, o, progress);
}

}  // namespace

AtlasQuery query_mesh(const std::string& atlas, const std::string& mesh, const std::string& landmarks,
                      const stats::RetrievalOptions& opts, const std::function<void(const stats::RetrievalProgress&)>& progress) {
  AtlasQuery out;
  out.query = mesh;
  const Candidates c = load_candidates(atlas);
  out.ids = c.ids;
  out.labels = c.labels;
  const shape_space::PreShape q = mesh_pre_shape(mesh, landmarks, c.grid, c.layout, c.param);
  out.result = nearest_to_mesh(c, q, opts, progress);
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

std::string query_inputs(const io::AtlasReader& r, const QueryItem& item, const QueryOptions& opts) {
  nlohmann::ordered_json j;
  j["mesh_sha256"] = sha256_file(item.mesh);
  j["landmarks_sha256"] = sha256_file(item.landmarks);
  j["k"] = opts.k;
  j["class_means"] = opts.class_means;
  j["distance"] = nlohmann::ordered_json::parse(to_json(shape_space::DistanceOptions()));
  // how the query mesh is parameterised (atlas_param_options); written only when it is not what
  // every query used before the options were read from the atlas (one start, area weight 2), so
  // the records made then still match exactly when they were made the same way
  const param::ParamOptions po = atlas_param_options(r);
  if (po.embedding_starts != 1 || po.embed.area_weight != 2.0)
    j["param"] = {{"embedding_starts", po.embedding_starts}, {"area_weight", po.embed.area_weight}};
  std::string ids;
  size_t n = 0;
  for (const auto& id : r.shape_ids())
    if (r.shape(id).grid_surface) {
      ids += id + "\n";
      ++n;
    }
  j["candidates"] = n;
  j["candidates_sha256"] = sha256_hex(ids);
  nlohmann::ordered_json means = nlohmann::ordered_json::array();
  if (opts.class_means)
    for (const auto& [label, name] : class_means(r.path())) means.push_back({label, name, r.mean(name).created});
  j["class_mean_records"] = means;
  return j.dump();
}

StoredQuery query_in_atlas(const std::string& atlas, const QueryItem& item, const QueryOptions& opts,
                           const std::function<void(int, int)>& progress) {
  ATLAS_REQUIRE(opts.k >= 1, "query_in_atlas: k >= 1 needed");
  ATLAS_REQUIRE(!item.name.empty() && item.name.find('/') == std::string::npos, "query_in_atlas: a query needs a name without '/'");
  const auto t0 = std::chrono::steady_clock::now();
  StoredQuery out;
  std::string inputs;
  {
    const io::AtlasReader r(atlas);
    inputs = query_inputs(r, item, opts);
    const auto names = r.query_names();
    if (std::find(names.begin(), names.end(), item.name) != names.end()) {
      io::QueryRecord q = r.query(item.name);
      if (q.options_json == inputs) {
        out.record = std::move(q);
        if (out.record.label != item.label || out.record.mesh != item.mesh || out.record.landmarks != item.landmarks) {
          out.record.label = item.label;
          out.record.mesh = item.mesh;
          out.record.landmarks = item.landmarks;
          out.record.created.clear();
          out.record.software_version.clear();
          io::AtlasWriter w(atlas);
          w.put_query(out.record);
          w.commit();
        }
        return out;
      }
    }
  }
  const Candidates c = load_candidates(atlas);
  const shape_space::PreShape q = mesh_pre_shape(item.mesh, item.landmarks, c.grid, c.layout, c.param);
  const int n = static_cast<int>(c.ids.size());
  const int k = std::min(opts.k, n);
  int means = opts.class_means ? static_cast<int>(class_means(atlas).size()) : 0, registered = 0, geodesics = 0, means_done = 0;
  auto report = [&] {
    if (progress) progress(registered + geodesics + means_done, n + std::max(k, geodesics) + means);
  };
  stats::RetrievalOptions ro;
  ro.k = opts.k;
  const stats::RetrievalResult res = nearest_to_mesh(c, q, ro, [&](const stats::RetrievalProgress& p) {
    registered = p.registered;
    geodesics = p.geodesics;
    report();
  });
  io::QueryRecord rec;
  rec.name = item.name;
  rec.mesh = item.mesh;
  rec.landmarks = item.landmarks;
  rec.label = item.label;
  rec.surface = q.surface();
  std::vector<double> labelled_d;
  std::vector<std::string> labelled;
  for (size_t i = 0; i < res.nearest.size(); ++i) {
    const size_t at = static_cast<size_t>(res.nearest[i]);
    rec.nearest.push_back(c.ids[at]);
    if (!c.labels[at].empty()) {
      labelled_d.push_back(res.distances[i]);
      labelled.push_back(c.labels[at]);
    }
  }
  rec.distances = Eigen::Map<const Eigen::VectorXd>(res.distances.data(), static_cast<Eigen::Index>(res.distances.size()));
  if (!labelled.empty())
    rec.predicted = stats::knn_predict(Eigen::Map<const Eigen::VectorXd>(labelled_d.data(), static_cast<Eigen::Index>(labelled_d.size())),
                                       labelled, static_cast<int>(labelled.size()));
  rec.geodesics_computed = res.computed;
  rec.geodesics_skipped = res.skipped;
  geodesics = res.computed;
  if (opts.class_means) {
    const ClassMeanDistances cm = class_mean_distances(atlas, q, {}, [&](int done, int total) {
      means_done = done;
      means = total;
      report();
    });
    rec.mean_classes = cm.classes;
    rec.mean_distances = cm.d.size() ? Eigen::VectorXd(cm.d.row(0).transpose()) : Eigen::VectorXd();
    Eigen::Index best = -1;
    for (Eigen::Index j = 0; j < rec.mean_distances.size(); ++j)
      if (best < 0 || rec.mean_distances[j] < rec.mean_distances[best]) best = j;  // strict: the first of equals
    if (best >= 0) rec.nearest_mean = rec.mean_classes[static_cast<size_t>(best)];
  }
  rec.options_json = inputs;
  {
    io::AtlasWriter w(atlas);
    w.put_query(rec);
    w.commit();
  }
  out.record = std::move(rec);
  out.computed = true;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace atlas::pipeline

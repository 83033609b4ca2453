#include "atlas/pipeline/statistics_workflow.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <chrono>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <optional>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/sha256.h"
#include "atlas/core/threads.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/stats/classify.h"

namespace atlas::pipeline {
namespace {

Points standard_landmarks(const io::AtlasReader& r) {
  if (auto st = r.standard_landmarks()) return st->positions;
  return Points();
}

// The stored PCA model with its mean as a pre-shape, and its modes as #N x 3 fields.
struct Model {
  shape_space::PreShape mean;
  stats::TangentPca pca;
};

Model load_model(const std::string& atlas) {
  const io::AtlasReader r(atlas);
  const auto m = r.pca_model();
  if (!m) throw IoError(atlas, "no PCA model (run atlas pca first)");
  const int n = static_cast<int>(m->mean.rows());
  Model out{shape_space::PreShape::normalised(r.grid(), m->mean, standard_landmarks(r)), {}};
  out.pca.variance = m->variance;
  out.pca.scores = m->scores;
  for (Eigen::Index k = 0; k < m->basis.cols(); ++k) {
    Points e(n, 3);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) e(i, c) = m->basis(3 * i + c, k);
    out.pca.modes.push_back(std::move(e));
  }
  out.pca.total_variance = m->variance.sum();
  return out;
}

// The stored matrix (when computed with `options`) grown by the shapes of `ids` it lacks, in that
// order: the stored shapes keep their rows, new rows start uncomputed (diagonal aside).
io::DistanceMatrix grown_matrix(const std::optional<io::DistanceMatrix>& old, const std::string& options,
                                const std::vector<std::string>& ids) {
  const bool reuse = old && old->options_json == options;
  io::DistanceMatrix M;
  M.ids = reuse ? old->ids : std::vector<std::string>();
  for (const auto& id : ids)
    if (std::find(M.ids.begin(), M.ids.end(), id) == M.ids.end()) M.ids.push_back(id);
  const Eigen::Index N = static_cast<Eigen::Index>(M.ids.size());
  M.d = Eigen::MatrixXd::Zero(N, N);
  M.computed = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Zero(N, N);
  M.computed.diagonal().setOnes();
  M.options_json = options;
  if (reuse) {
    const Eigen::Index n_old = static_cast<Eigen::Index>(old->ids.size());  // the first n_old of M.ids
    M.d.topLeftCorner(n_old, n_old) = old->d;
    M.computed.topLeftCorner(n_old, n_old) = old->computed;
  }
  return M;
}

Points shoot(const shape_space::PreShape& mu, const Points& v, const shape_space::ExpOptions& o) {
  const shape_space::ExpResult e = shape_space::exp_map(mu, v, o);
  const Points f = e.status == shape_space::ExpStatus::Converged && e.f.allFinite() ? e.f : Points(mu.surface() + v);
  return shape_space::PreShape::normalised(mu.shared_grid(), f, mu.landmarks()).surface();
}

}  // namespace

std::vector<std::string> shapes_of_class(const io::AtlasReader& r, const std::string& label) {
  std::vector<std::string> out;
  for (const auto& id : r.shape_ids()) {
    const io::ShapeRecord s = r.shape(id);
    if (s.grid_surface && (label.empty() || s.label == label)) out.push_back(id);
  }
  if (out.empty())
    throw IoError(r.path(), label.empty() ? "no parameterised shapes" : "no parameterised shapes of class '" + label + "'");
  return out;
}

StoredMean mean_in_atlas(const std::string& atlas, const std::vector<std::string>& ids, const std::string& name,
                         const stats::KarcherOptions& o, const std::function<void(const stats::KarcherProgress&)>& progress) {
  ATLAS_REQUIRE(!name.empty() && name.find('/') == std::string::npos && name.find("__") == std::string::npos &&
                    name.find(':') == std::string::npos,
                "the mean's name '" + name + "' cannot be used: it must be non-empty, without '/', ':' or '__'");
  std::vector<std::string> resolved;
  std::vector<shape_space::PreShape> shapes;
  {
    const io::AtlasReader r(atlas);
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& s : ids) {
      resolved.push_back(resolve_shape(r, s));
      if (std::count(resolved.begin(), resolved.end(), resolved.back()) > 1)
        throw InvalidArgument("the mean's shapes: " + resolved.back() + " is given twice");
      shapes.push_back(load_pre_shape(r, resolved.back(), grid));
    }
  }
  ATLAS_REQUIRE(!shapes.empty(), "mean_in_atlas: no shapes");
  StoredMean out{name, std::move(resolved), stats::karcher_mean(shapes, o, progress)};
  const stats::KarcherResult& k = out.result;
  io::MeanRecord rec;
  rec.name = name;
  rec.surface = k.mean.surface();
  rec.landmarks = k.mean.landmarks();
  rec.shape_ids = out.ids;
  rec.distances.resize(static_cast<Eigen::Index>(k.logs.size()));
  for (size_t i = 0; i < k.logs.size(); ++i) {
    rec.distances[static_cast<Eigen::Index>(i)] = k.logs[i].distance;
    rec.shooting.push_back(k.logs[i].v);
  }
  const Eigen::Index it = static_cast<Eigen::Index>(k.trace.size());
  rec.sum_squares.resize(it);
  rec.gradient_norm.resize(it);
  rec.step.resize(it);
  for (Eigen::Index i = 0; i < it; ++i) {
    rec.sum_squares[i] = k.trace[static_cast<size_t>(i)].sum_squares;
    rec.gradient_norm[i] = k.trace[static_cast<size_t>(i)].gradient_norm;
    rec.step[i] = k.trace[static_cast<size_t>(i)].step;
  }
  rec.status = stats::to_string(k.status);
  rec.options_json = "{\"karcher\": " + to_json(o) + ", \"start\": \"" + out.ids[static_cast<size_t>(k.start)] + "\"}";
  io::AtlasWriter w(atlas);
  // the previous mean of this name and its registrations go; the new ones come in one commit
  w.put_mean(rec);
  for (size_t i = 0; i < k.logs.size(); ++i) {
    io::RegistrationRecord reg;
    reg.fixed = io::mean_key(name);
    reg.moving = out.ids[i];
    reg.rotation = k.logs[i].registration.rotation;
    reg.gamma = k.logs[i].registration.gamma;
    reg.energy = k.logs[i].registration.energy;
    reg.status = registration::to_string(k.logs[i].registration.status);
    reg.options_json = "{\"registration\": " + to_json(o.log.registration) + ", \"mean\": \"" + name + "\"}";
    w.put_registration(reg);
  }
  w.commit();
  return out;
}

shape_space::PreShape load_mean(const io::AtlasReader& r, const std::string& name) {
  const io::MeanRecord m = r.mean(name);
  try {
    return shape_space::PreShape(r.grid(), m.surface, m.landmarks);
  } catch (const Error& e) {
    throw IoError(r.path(), "mean " + name + ": " + e.what());
  }
}

StoredPca pca_in_atlas(const std::string& atlas, const std::string& mean, int modes) {
  StoredPca out;
  out.mean = mean;
  io::MeanRecord m;
  std::optional<shape_space::PreShape> mu;
  {
    const io::AtlasReader r(atlas);
    m = r.mean(mean);
    mu = load_mean(r, mean);
  }
  out.ids = m.shape_ids;
  if (m.shape_ids.size() < 2)
    throw IoError(atlas, "mean '" + mean + "' is of " + std::to_string(m.shape_ids.size()) +
                             " shape: a PCA needs the mean of at least 2 shapes");
  out.pca = stats::tangent_pca(*mu, m.shooting, modes);
  const Eigen::Index k = out.pca.variance.size();
  if (k == 0)
    throw IoError(atlas, "the shapes of mean '" + mean + "' do not vary about it (every shooting vector is 0): no PCA mode to store");
  const Eigen::Index n = mu->surface().rows();
  io::PcaModel model;
  model.mean = mu->surface();
  model.basis.resize(3 * n, k);
  for (Eigen::Index j = 0; j < k; ++j)
    for (Eigen::Index i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) model.basis(3 * i + c, j) = out.pca.modes[static_cast<size_t>(j)](i, c);
  model.variance = out.pca.variance;
  model.noise_variance = 0;
  model.shape_ids = m.shape_ids;
  model.scores = out.pca.scores;
  model.mean_name = mean;
  model.options_json = "{\"mean\": \"" + mean + "\", \"modes\": " + std::to_string(modes) +
                       ", \"metric\": \"pull-back of L2 on q-maps at the mean\", \"total_variance\": " +
                       std::to_string(out.pca.total_variance) + "}";
  io::AtlasWriter w(atlas);
  w.put_pca_model(model);
  w.commit();
  return out;
}

std::vector<Points> mode_shapes(const std::string& atlas, int k, const std::vector<double>& t,
                                const shape_space::ExpOptions& o) {
  const Model m = load_model(atlas);
  if (k < 0 || k >= static_cast<int>(m.pca.modes.size()))
    throw IoError(atlas, "the PCA model has " + std::to_string(m.pca.modes.size()) + " modes; mode " +
                             std::to_string(k + 1) + " does not exist");
  std::vector<Points> out;
  const double sd = std::sqrt(std::max(0.0, m.pca.variance[k]));
  for (double x : t) out.push_back(shoot(m.mean, x * sd * m.pca.modes[static_cast<size_t>(k)], o));
  return out;
}

std::vector<Points> sample_shapes(const std::string& atlas, int n, std::uint64_t seed, const shape_space::ExpOptions& o) {
  const Model m = load_model(atlas);
  std::vector<Points> out;
  for (const Points& v : stats::sample_tangent(m.pca, n, seed)) out.push_back(shoot(m.mean, v, o));
  return out;
}

void DistanceJob::record(size_t task, double d) {
  const auto [i, j] = missing.at(task);
  const Eigen::Index a = rows[static_cast<size_t>(i)], b = rows[static_cast<size_t>(j)];
  stored.d(a, b) = stored.d(b, a) = d;
  stored.computed(a, b) = stored.computed(b, a) = 1;
}

io::DistanceMatrix DistanceJob::requested() const {
  const Eigen::Index n = static_cast<Eigen::Index>(ids.size());
  io::DistanceMatrix m;
  m.ids = ids;
  m.d.resize(n, n);
  m.computed.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      m.d(i, j) = stored.d(rows[static_cast<size_t>(i)], rows[static_cast<size_t>(j)]);
      m.computed(i, j) = stored.computed(rows[static_cast<size_t>(i)], rows[static_cast<size_t>(j)]);
    }
  m.options_json = options_json;
  return m;
}

DistanceJob prepare_distance_job(const std::string& atlas, const std::vector<std::string>& wanted,
                                 const shape_space::DistanceOptions& opts, bool load_shapes) {
  DistanceJob job;
  job.options = opts;
  std::optional<io::DistanceMatrix> old;
  {
    const io::AtlasReader r(atlas);
    if (wanted.empty()) {
      job.ids = shapes_of_class(r, "");
    } else {
      for (const auto& w : wanted) {
        job.ids.push_back(resolve_shape(r, w));
        if (std::count(job.ids.begin(), job.ids.end(), job.ids.back()) > 1)
          throw InvalidArgument("the distances' shapes: " + job.ids.back() + " is given twice");
      }
    }
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& id : job.ids) {
      job.shapes.push_back(load_pre_shape(r, id, grid));
      if (!load_shapes) break;
    }
    job.options.landmarks = job.shapes.front().landmarks();
    old = r.distances();
  }
  job.options_json = to_json(job.options);
  job.stored = grown_matrix(old, job.options_json, job.ids);
  const auto& all = job.stored.ids;
  const int n = static_cast<int>(job.ids.size());
  for (const auto& id : job.ids) job.rows.push_back(std::find(all.begin(), all.end(), id) - all.begin());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Index a = job.rows[static_cast<size_t>(i)], b = job.rows[static_cast<size_t>(j)];
      if (job.stored.computed(a, b) && job.stored.computed(b, a)) ++job.reused;
      else job.missing.emplace_back(i, j);
    }
  job.layout_changed = !(old && old->options_json == job.options_json && old->ids == all);
  return job;
}

void store_distance_job(io::AtlasWriter& w, const DistanceJob& job) {
  w.put_distances(job.stored);
  w.commit();
}

void store_distance_job(const std::string& atlas, const DistanceJob& job) {
  io::AtlasWriter w(atlas);
  store_distance_job(w, job);
}

StoredDistances distances_in_atlas(const std::string& atlas, const std::vector<std::string>& wanted,
                                   const shape_space::DistanceOptions& opts, int batch,
                                   const std::function<void(const DistancesProgress&)>& progress, bool parallel_pairs) {
  ATLAS_REQUIRE(batch >= 1, "distances_in_atlas: batch must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  StoredDistances out;
  // the atlas's lock for the whole run, taken before the stored matrix is read: every batch
  // commits the whole matrix, so a writer committing in between would lose its pairs (and a
  // second writer is refused at once, not after its work)
  io::AtlasWriter writer(atlas);
  DistanceJob job = prepare_distance_job(atlas, wanted, opts);
  out.reused = job.reused;
  const int total = static_cast<int>(job.missing.size());
  ThreadBudget budget;
  const int threads = parallel_pairs ? budget.threads() : 1;
  for (int start = 0; start < total; start += batch * std::max(threads, 2)) {
    const int end = std::min(total, start + batch * std::max(threads, 2));
    std::vector<double> d(static_cast<size_t>(end - start));
    std::vector<std::exception_ptr> errors(d.size());
    auto pair = [&](int t) {
      try {
        const auto [i, j] = job.missing[static_cast<size_t>(t)];
        const auto& a = job.shapes[static_cast<size_t>(i)];
        d[static_cast<size_t>(t - start)] =
            shape_space::shape_distance(a.grid(), a.surface(), job.shapes[static_cast<size_t>(j)].surface(), job.options).distance;
      } catch (...) {
        errors[static_cast<size_t>(t - start)] = std::current_exception();
      }
    };
    if (threads > 1) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (int t = start; t < end; ++t) pair(t);
    } else {
      // no region at all: even an inactive one (if(false)) would serialise the pair's own loops
      for (int t = start; t < end; ++t) pair(t);
    }
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
    for (int t = start; t < end; ++t) job.record(static_cast<size_t>(t), d[static_cast<size_t>(t - start)]);
    out.computed = end;
    store_distance_job(writer, job);  // what is finished is kept, whatever happens next
    if (progress) progress({end, total});
  }
  if (total == 0 && job.layout_changed) store_distance_job(writer, job);  // new shapes or options, nothing to compute: store the layout
  out.matrix = job.requested();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

namespace {

nlohmann::json pairs_json(const std::vector<std::pair<std::string, std::string>>& p) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& [a, b] : p) j.push_back({a, b});
  return j;
}

std::vector<std::pair<std::string, std::string>> pairs_from(const nlohmann::json& j, const std::string& path) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!j.is_array()) throw IoError(path, "'pairs' must be an array of [id, id]");
  for (const auto& e : j) {
    if (!e.is_array() || e.size() != 2 || !e[0].is_string() || !e[1].is_string())
      throw IoError(path, "'pairs' must be an array of [id, id]");
    out.emplace_back(e[0].get<std::string>(), e[1].get<std::string>());
  }
  return out;
}

nlohmann::json parse_json_file(const std::string& path, const char* kind) {
  const std::string text = read_file(path);
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object() || j.value("kind", "") != kind) throw IoError(path, std::string("not a ShapeAtlas ") + kind + " file");
    return j;
  } catch (const nlohmann::json::parse_error& e) {
    // the position, not the parser's own text (which echoes the bytes read, binary ones too)
    throw IoError(path, std::string("not a ShapeAtlas ") + kind + " file: not valid JSON (" +
                            (text.find('\0') != std::string::npos ? "binary data; " : "") + "syntax error at byte " +
                            std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path, std::string("not a ShapeAtlas ") + kind + " file (" + e.what() + ")");
  }
}

shape_space::DistanceOptions task_options(const std::string& json, const std::string& where) {
  try {
    return distance_options_from_json(json);
  } catch (const Error& e) {
    throw IoError(where, std::string("bad options: ") + e.what());
  }
}

}  // namespace

std::string shape_fingerprint(const io::AtlasReader& r, const std::string& id) {
  const std::optional<Points> surface = r.grid_surface(id);  // not the mesh: only the surface is hashed
  if (!surface) throw IoError(r.path(), "shape " + id + " is not parameterised");
  const Points& f = *surface;
  return sha256_hex(std::string_view(reinterpret_cast<const char*>(f.data()), static_cast<size_t>(f.size()) * sizeof(double)));
}

std::vector<DistanceTask> plan_distances(const std::string& atlas, const std::vector<std::string>& wanted,
                                         const shape_space::DistanceOptions& opts, int parts) {
  ATLAS_REQUIRE(parts >= 1, "plan_distances: parts must be >= 1");
  const DistanceJob job = prepare_distance_job(atlas, wanted, opts, false);
  // the absolute path, so that a task runs from any folder that reaches the same file system
  std::error_code ec;
  const std::filesystem::path abs = std::filesystem::absolute(atlas, ec);
  std::vector<DistanceTask> tasks(static_cast<size_t>(parts),
                                  DistanceTask{ec ? atlas : abs.lexically_normal().string(), job.options_json, {}, {}});
  size_t next = 0;
  for (const auto& [i, j] : job.missing)
    tasks[next++ % tasks.size()].pairs.emplace_back(job.ids[static_cast<size_t>(i)], job.ids[static_cast<size_t>(j)]);
  const io::AtlasReader r(atlas);
  std::map<std::string, std::string> fp;
  for (auto& t : tasks)
    for (const auto& [a, b] : t.pairs)
      for (const auto& id : {a, b}) {
        if (!fp.count(id)) fp[id] = shape_fingerprint(r, id);
        t.fingerprints[id] = fp[id];
      }
  return tasks;
}

namespace {

nlohmann::json fingerprints_json(const std::map<std::string, std::string>& fp) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, h] : fp) j[id] = h;
  return j;
}

// "shapes": {id: fingerprint}; absent in files written before the fingerprints existed
std::map<std::string, std::string> fingerprints_from(const nlohmann::json& j, const std::string& path) {
  std::map<std::string, std::string> fp;
  if (!j.contains("shapes")) return fp;
  if (!j["shapes"].is_object()) throw IoError(path, "'shapes' must map shape ids to fingerprints");
  for (const auto& [id, h] : j["shapes"].items()) {
    if (!h.is_string()) throw IoError(path, "'shapes' must map shape ids to fingerprints");
    fp[id] = h.get<std::string>();
  }
  return fp;
}

// every id of the pairs must have a fingerprint when any has (a file edited by hand otherwise)
void require_fingerprints(const std::vector<std::pair<std::string, std::string>>& pairs,
                          const std::map<std::string, std::string>& fp, const std::string& path) {
  if (fp.empty()) return;
  for (const auto& [a, b] : pairs)
    for (const auto& id : {a, b})
      if (!fp.count(id)) throw IoError(path, "shape " + id + " of its pairs has no fingerprint in 'shapes'");
}

}  // namespace

void write_distance_task(const std::string& path, const DistanceTask& t) {
  nlohmann::json j;
  j["kind"] = "distance task";
  j["atlas"] = t.atlas;
  j["options"] = nlohmann::json::parse(t.options_json);
  j["pairs"] = pairs_json(t.pairs);
  if (!t.fingerprints.empty()) j["shapes"] = fingerprints_json(t.fingerprints);
  write_file_atomic(path, j.dump(1) + "\n");
}

DistanceTask read_distance_task(const std::string& path) {
  const nlohmann::json j = parse_json_file(path, "distance task");
  DistanceTask t;
  if (!j.contains("atlas") || !j["atlas"].is_string() || !j.contains("options") || !j.contains("pairs"))
    throw IoError(path, "a distance task needs 'atlas', 'options' and 'pairs'");
  t.atlas = j["atlas"].get<std::string>();
  t.options_json = j["options"].dump();
  task_options(t.options_json, path);  // checked here, once
  t.pairs = pairs_from(j["pairs"], path);
  t.fingerprints = fingerprints_from(j, path);
  require_fingerprints(t.pairs, t.fingerprints, path);
  return t;
}

DistanceTaskResult run_distance_task(const DistanceTask& t) {
  DistanceTaskResult out;
  out.options_json = t.options_json;
  out.pairs = t.pairs;
  out.fingerprints = t.fingerprints;
  out.distances.assign(t.pairs.size(), 0.0);
  if (t.pairs.empty()) return out;
  shape_space::DistanceOptions o = task_options(t.options_json, t.atlas);
  std::map<std::string, shape_space::PreShape> shapes;
  {
    const io::AtlasReader r(t.atlas);
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& [a, b] : t.pairs)
      for (const auto& id : {a, b})
        if (!shapes.count(id)) {
          const auto f = t.fingerprints.find(id);
          if (f != t.fingerprints.end() && shape_fingerprint(r, id) != f->second)
            throw IoError(t.atlas, "shape " + id + " is not the one the task was planned for (another atlas, or the shape was replaced)");
          shapes.emplace(id, load_pre_shape(r, resolve_shape(r, id), grid));
        }
    o.landmarks = shapes.begin()->second.landmarks();
  }
  const int n = static_cast<int>(t.pairs.size());
  std::vector<std::exception_ptr> errors(t.pairs.size());
  ThreadBudget budget;  // one pair per thread, as distances_in_atlas does
#pragma omp parallel for schedule(dynamic, 1) num_threads(budget.threads()) if (budget.threads() > 1)
  for (int k = 0; k < n; ++k) {
    try {
      const auto& [a, b] = t.pairs[static_cast<size_t>(k)];
      const auto& pa = shapes.at(a);
      out.distances[static_cast<size_t>(k)] = shape_space::shape_distance(pa.grid(), pa.surface(), shapes.at(b).surface(), o).distance;
    } catch (...) {
      errors[static_cast<size_t>(k)] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return out;
}

void write_distance_result(const std::string& path, const DistanceTaskResult& r) {
  nlohmann::json j;
  j["kind"] = "distance result";
  j["options"] = nlohmann::json::parse(r.options_json);
  j["pairs"] = pairs_json(r.pairs);
  j["distances"] = r.distances;
  if (!r.fingerprints.empty()) j["shapes"] = fingerprints_json(r.fingerprints);
  write_file_atomic(path, j.dump(1) + "\n");
}

DistanceTaskResult read_distance_result(const std::string& path) {
  const nlohmann::json j = parse_json_file(path, "distance result");
  DistanceTaskResult r;
  if (!j.contains("options") || !j.contains("pairs") || !j.contains("distances") || !j["distances"].is_array())
    throw IoError(path, "a distance result needs 'options', 'pairs' and 'distances'");
  r.options_json = j["options"].dump();
  r.pairs = pairs_from(j["pairs"], path);
  for (const auto& d : j["distances"]) {
    if (!d.is_number() || !std::isfinite(d.get<double>()) || d.get<double>() < 0)
      throw IoError(path, "'distances' must hold finite non-negative numbers");
    r.distances.push_back(d.get<double>());
  }
  if (r.distances.size() != r.pairs.size()) throw IoError(path, "as many distances as pairs are needed");
  r.fingerprints = fingerprints_from(j, path);
  require_fingerprints(r.pairs, r.fingerprints, path);
  r.source = path;
  return r;
}

StoredDistances merge_distances(const std::string& atlas, const std::vector<DistanceTaskResult>& results) {
  const auto t0 = std::chrono::steady_clock::now();
  StoredDistances out;
  if (results.empty()) return out;
  const std::string options = results.front().options_json;
  auto where = [&](const DistanceTaskResult& r) { return r.source.empty() ? atlas : r.source; };
  for (const auto& r : results)
    if (r.options_json != options)
      throw IoError(where(r), "computed with other options than " + (results.front().source.empty() ? std::string("the first result")
                                                                                                     : results.front().source));
  io::AtlasWriter w(atlas);  // the lock before the stored matrix is read (the merged matrix replaces it whole)
  std::optional<io::DistanceMatrix> old;
  std::vector<std::string> known;
  {
    const io::AtlasReader r(atlas);
    old = r.distances();
    known = r.shape_ids();
  }
  task_options(options, where(results.front()));  // valid options
  if (old && !old->ids.empty() && old->options_json != options)
    throw IoError(where(results.front()), "computed with other options than the distances stored in " + atlas +
                                              " (recompute, or store them elsewhere)");
  std::vector<std::string> ids;
  {
    const io::AtlasReader r(atlas);
    std::map<std::string, std::string> fp;  // the atlas's shapes' fingerprints, as needed
    for (const auto& res : results)
      for (const auto& [a, b] : res.pairs)
        for (const auto& id : {a, b}) {
          if (std::find(known.begin(), known.end(), id) == known.end())
            throw IoError(where(res), "its shape " + id + " is not in " + atlas);
          const auto f = res.fingerprints.find(id);
          if (f != res.fingerprints.end()) {
            if (!fp.count(id)) fp[id] = shape_fingerprint(r, id);
            if (fp[id] != f->second)
              throw IoError(where(res), "its shape " + id + " is not " + atlas + "'s " + id +
                                            " (computed on another atlas, or the shape was replaced): nothing merged");
          }
          ids.push_back(id);
        }
  }
  io::DistanceMatrix M = grown_matrix(old, options, ids);
  const std::vector<std::string>& all = M.ids;
  auto index = [&](const std::string& id) { return static_cast<Eigen::Index>(std::find(all.begin(), all.end(), id) - all.begin()); };
  for (const auto& r : results)
    for (size_t k = 0; k < r.pairs.size(); ++k) {
      const Eigen::Index a = index(r.pairs[k].first), b = index(r.pairs[k].second);
      if (M.computed(a, b)) ++out.reused;
      else ++out.computed;
      M.d(a, b) = M.d(b, a) = r.distances[k];
      M.computed(a, b) = M.computed(b, a) = 1;
    }
  w.put_distances(M);
  w.commit();
  out.matrix = M;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

MeshClassification classify_mesh(const std::string& atlas, const std::string& mesh_path, const std::string& landmark_path,
                                 int k, const shape_space::DistanceOptions& opts) {
  ATLAS_REQUIRE(k >= 1, "classify_mesh: k >= 1 needed");
  std::vector<std::string> ids, labels;
  std::vector<shape_space::PreShape> shapes;
  std::shared_ptr<const sphere::Grid> grid;
  Points standard;
  io::StandardLandmarks layout;
  param::ParamOptions param;  // the atlas's own, so the new mesh is parameterised like its shapes
  {
    const io::AtlasReader r(atlas);
    grid = std::make_shared<const sphere::Grid>(r.grid());
    standard = standard_landmarks(r);
    if (auto st = r.standard_landmarks()) layout = *st;
    param = atlas_param_options(r);
    for (const auto& id : shapes_of_class(r, "")) {
      const std::string label = r.shape(id).label;
      if (label.empty()) continue;
      ids.push_back(id);
      labels.push_back(label);
      shapes.push_back(load_pre_shape(r, id, grid));
    }
    if (ids.empty()) throw IoError(atlas, "no labelled, parameterised shapes to classify against");
  }
  const shape_space::PreShape query = mesh_pre_shape(mesh_path, landmark_path, grid, layout, param);
  shape_space::DistanceOptions o = opts;
  o.landmarks = standard;
  const int n = static_cast<int>(ids.size());
  std::vector<double> d(static_cast<size_t>(n));
  std::vector<std::exception_ptr> errors(d.size());
  ThreadBudget budget;
#pragma omp parallel for schedule(dynamic, 1) num_threads(budget.threads()) if (budget.threads() > 1)
  for (int i = 0; i < n; ++i) {
    try {
      d[static_cast<size_t>(i)] = shape_space::shape_distance(*grid, shapes[static_cast<size_t>(i)].surface(), query.surface(), o).distance;
    } catch (...) {
      errors[static_cast<size_t>(i)] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  MeshClassification out;
  out.predicted = stats::knn_predict(Eigen::Map<const Eigen::VectorXd>(d.data(), n), labels, k);
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return d[static_cast<size_t>(a)] < d[static_cast<size_t>(b)]; });
  for (int i : order) {
    out.neighbours.emplace_back(ids[static_cast<size_t>(i)], d[static_cast<size_t>(i)]);
    out.labels.push_back(labels[static_cast<size_t>(i)]);
  }
  return out;
}

std::vector<std::string> labels_of(const io::AtlasReader& r, const std::vector<std::string>& ids) {
  std::vector<std::string> out;
  for (const auto& id : ids) out.push_back(r.shape(resolve_shape(r, id)).label);
  return out;
}

Eigen::MatrixXd q_distance_matrix(const io::AtlasReader& r, const std::vector<std::string>& ids) {
  auto grid = std::make_shared<const sphere::Grid>(r.grid());
  std::vector<shape_space::PreShape> s;
  for (const auto& id : ids) s.push_back(load_pre_shape(r, resolve_shape(r, id), grid));
  const Eigen::Index n = static_cast<Eigen::Index>(s.size());
  const Eigen::VectorXd& w = grid->weights();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j)
      D(i, j) = D(j, i) =
          std::sqrt((w.asDiagonal() * (s[static_cast<size_t>(i)].q() - s[static_cast<size_t>(j)].q()).rowwise().squaredNorm()).sum());
  return D;
}

}  // namespace atlas::pipeline

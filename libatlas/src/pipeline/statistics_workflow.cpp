#include "atlas/pipeline/statistics_workflow.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <map>
#include <memory>
#include <optional>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/options_json.h"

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
                "mean_in_atlas: the name must be non-empty, without '/', ':' or '__'");
  std::vector<std::string> resolved;
  std::vector<shape_space::PreShape> shapes;
  {
    const io::AtlasReader r(atlas);
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& s : ids) {
      resolved.push_back(resolve_shape(r, s));
      if (std::count(resolved.begin(), resolved.end(), resolved.back()) > 1)
        throw InvalidArgument("mean_in_atlas: shape " + resolved.back() + " is given twice");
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
  out.pca = stats::tangent_pca(*mu, m.shooting, modes);
  const Eigen::Index k = out.pca.variance.size();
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

StoredDistances distances_in_atlas(const std::string& atlas, const std::vector<std::string>& wanted,
                                   const shape_space::DistanceOptions& opts, int batch,
                                   const std::function<void(const DistancesProgress&)>& progress) {
  ATLAS_REQUIRE(batch >= 1, "distances_in_atlas: batch must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  StoredDistances out;
  std::vector<shape_space::PreShape> shapes;
  shape_space::DistanceOptions o = opts;
  std::optional<io::DistanceMatrix> old;
  std::vector<std::string> ids;
  {
    const io::AtlasReader r(atlas);
    if (wanted.empty()) {
      ids = shapes_of_class(r, "");
    } else {
      for (const auto& w : wanted) {
        ids.push_back(resolve_shape(r, w));
        if (std::count(ids.begin(), ids.end(), ids.back()) > 1)
          throw InvalidArgument("distances_in_atlas: shape " + ids.back() + " is given twice");
      }
    }
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& id : ids) shapes.push_back(load_pre_shape(r, id, grid));
    o.landmarks = shapes.front().landmarks();
    old = r.distances();
  }
  const std::string options = to_json(o);
  // the stored matrix covers every shape ever asked for (under these options): the union of the
  // stored ids and these; the result is the requested block of it
  std::vector<std::string> all = old && old->options_json == options ? old->ids : std::vector<std::string>();
  for (const auto& id : ids)
    if (std::find(all.begin(), all.end(), id) == all.end()) all.push_back(id);
  const Eigen::Index N = static_cast<Eigen::Index>(all.size()), n = static_cast<Eigen::Index>(ids.size());
  io::DistanceMatrix M;
  M.ids = all;
  M.d = Eigen::MatrixXd::Zero(N, N);
  M.computed = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Zero(N, N);
  M.computed.diagonal().setOnes();
  M.options_json = options;
  if (old && old->options_json == options) {
    const Eigen::Index n_old = static_cast<Eigen::Index>(old->ids.size());  // the first n_old of `all`
    M.d.topLeftCorner(n_old, n_old) = old->d;
    M.computed.topLeftCorner(n_old, n_old) = old->computed;
  }
  std::vector<Eigen::Index> at(static_cast<size_t>(n));  // requested shape -> row of M
  for (Eigen::Index i = 0; i < n; ++i)
    at[static_cast<size_t>(i)] = std::find(all.begin(), all.end(), ids[static_cast<size_t>(i)]) - all.begin();
  std::vector<std::pair<Eigen::Index, Eigen::Index>> tasks;  // indices into `ids`
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const Eigen::Index a = at[static_cast<size_t>(i)], b = at[static_cast<size_t>(j)];
      if (M.computed(a, b) && M.computed(b, a)) ++out.reused;
      else tasks.emplace_back(i, j);
    }
  const int total = static_cast<int>(tasks.size());
  auto store = [&] {
    io::AtlasWriter w(atlas);
    w.put_distances(M);
    w.commit();
  };
  const bool unchanged = old && old->options_json == options && old->ids == all;
  ThreadBudget budget;
  const int threads = budget.threads();
  for (int start = 0; start < total; start += batch * threads) {
    const int end = std::min(total, start + batch * threads);
    std::vector<double> d(static_cast<size_t>(end - start));
    std::vector<std::exception_ptr> errors(d.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1)
    for (int t = start; t < end; ++t) {
      try {
        const auto [i, j] = tasks[static_cast<size_t>(t)];
        d[static_cast<size_t>(t - start)] =
            shape_space::shape_distance(shapes[static_cast<size_t>(i)].grid(), shapes[static_cast<size_t>(i)].surface(),
                                        shapes[static_cast<size_t>(j)].surface(), o)
                .distance;
      } catch (...) {
        errors[static_cast<size_t>(t - start)] = std::current_exception();
      }
    }
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
    for (int t = start; t < end; ++t) {
      const auto [i, j] = tasks[static_cast<size_t>(t)];
      const Eigen::Index a = at[static_cast<size_t>(i)], b = at[static_cast<size_t>(j)];
      M.d(a, b) = M.d(b, a) = d[static_cast<size_t>(t - start)];
      M.computed(a, b) = M.computed(b, a) = 1;
    }
    out.computed = end;
    store();  // what is finished is kept, whatever happens next
    if (progress) progress({end, total});
  }
  if (total == 0 && !unchanged) store();  // new shapes or options, nothing to compute: store the layout
  io::DistanceMatrix& m = out.matrix;
  m.ids = ids;
  m.d.resize(n, n);
  m.computed.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      m.d(i, j) = M.d(at[static_cast<size_t>(i)], at[static_cast<size_t>(j)]);
      m.computed(i, j) = M.computed(at[static_cast<size_t>(i)], at[static_cast<size_t>(j)]);
    }
  m.options_json = options;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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

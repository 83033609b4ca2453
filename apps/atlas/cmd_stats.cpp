// atlas mean | pca | sample: statistics of the shapes of an atlas (docs/statistics.md).
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <type_traits>
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/cluster/mpi_distances.h"
#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/grid_export.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/sphere/grid.h"
#include "atlas/pipeline/class_means.h"
#include "atlas/stats/classify.h"
#include "commands.h"
#include "timing.h"
#include "progress.h"

namespace atlas::app {
namespace {

// A list option naming the same shape twice (as written; a name and the id of one shape are
// found by the library)
template <class T>
void check_distinct(const std::vector<T>& v, const char* option) {
  auto text = [](const T& x) {
    if constexpr (std::is_same_v<T, std::string>) return x;
    else return std::to_string(x);
  };
  for (size_t i = 0; i < v.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (v[i] == v[j]) throw UsageError(std::string(option) + ": " + text(v[i]) + " is given twice");
}

struct MeanArgs {
  std::string atlas, label, name = "mean";
  std::vector<std::string> shapes;
  int max_iterations = 12;
  double tolerance = 0.1;
  bool json = false, serial_shapes = false;
};

int run_mean(const MeanArgs& a) {
  const CommandClock clock;
  if (!a.label.empty() && !a.shapes.empty()) throw UsageError("give --class or --shapes, not both");
  check_distinct(a.shapes, "--shapes");
  std::vector<std::string> ids = a.shapes;
  if (ids.empty()) ids = pipeline::shapes_of_class(io::AtlasReader(a.atlas), a.label);
  stats::KarcherOptions o;
  o.max_iterations = a.max_iterations;
  o.tolerance = a.tolerance;
  o.parallel_shapes = !a.serial_shapes;
  std::optional<Progress> bar;
  int iteration = -1;
  std::ostream& out = a.json ? std::cerr : std::cout;  // --json keeps stdout for the JSON
  const auto run = pipeline::mean_in_atlas(a.atlas, ids, a.name, o, [&](const stats::KarcherProgress& p) {
    if (p.accepted) {
      const auto& it = *p.accepted;
      out << "iteration " << p.iteration << ": F " << std::setprecision(6) << it.sum_squares << ", |grad| "
          << it.gradient_norm << " (" << std::setprecision(3) << it.gradient_norm / std::max(it.spread, 1e-300)
          << " of the spread " << std::setprecision(6) << it.spread << "), step " << it.step
          << (it.rejected ? " after " + std::to_string(it.rejected) + " halvings" : std::string())
          << (it.exp_converged ? "" : " (linear step)") << ", " << std::setprecision(3) << it.seconds << " s\n"
          << std::defaultfloat;
      return;
    }
    if (p.iteration != iteration) {
      iteration = p.iteration;
      bar.emplace("mean", 5.0);
    }
    bar->update(p.shapes_done, p.shapes, "log maps, iteration " + std::to_string(p.iteration));
  });
  const auto& r = run.result;
  if (a.json) {
    nlohmann::json j;
    j["mean"] = run.name;
    j["ids"] = run.ids;
    j["status"] = stats::to_string(r.status);
    j["iterations"] = static_cast<int>(r.trace.size()) - 1;
    j["start"] = run.ids[static_cast<size_t>(r.start)];
    nlohmann::json trace = nlohmann::json::array();
    for (const auto& it : r.trace)
      trace.push_back({{"sum_squares", it.sum_squares}, {"gradient_norm", it.gradient_norm}, {"spread", it.spread},
                       {"step", it.step}, {"rejected", it.rejected}, {"seconds", it.seconds}});
    j["trace"] = trace;
    j["sum_squares"] = r.trace.back().sum_squares;
    nlohmann::json d;
    for (size_t i = 0; i < r.logs.size(); ++i) d[run.ids[i]] = r.logs[i].distance;
    j["distances"] = d;
    j["seconds"] = r.seconds;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "mean '" << run.name << "' of " << run.ids.size() << " shapes: " << stats::to_string(r.status) << " after "
            << r.trace.size() - 1 << " steps, F " << r.trace.front().sum_squares << " -> " << r.trace.back().sum_squares
            << ", " << r.seconds << " s (started from " << run.ids[static_cast<size_t>(r.start)] << ")\n";
  for (size_t i = 0; i < r.logs.size(); ++i) std::cout << "  d(mean, " << run.ids[i] << ") = " << r.logs[i].distance << "\n";
  std::cout << "stored /means/" << run.name << " and the shapes' registrations onto it in " << a.atlas << "\n";
  std::cout << clock.line({{"mean", r.seconds}});
  return 0;
}

void write_surfaces(const std::string& dir, const sphere::Grid& g, const std::vector<Points>& surfaces,
                    const std::vector<std::string>& names) {
  make_output_dir(dir);
  std::vector<std::string> files;
  for (const auto& n : names) files.push_back(dir + "/" + n);
  pipeline::write_surfaces(g, surfaces, files);
}

struct PcaArgs {
  std::string atlas, mean = "mean", export_dir;
  int modes = 0, export_modes = 3;
  bool json = false, force = false;
};

int run_pca(const PcaArgs& a) {
  const std::vector<double> ts = {-2, -1, 0, 1, 2};
  std::vector<std::string> files;
  auto mode_file = [](int k, double t) {
    std::ostringstream s;
    s << "mode" << k + 1 << "_" << (t < 0 ? "m" : "p") << std::abs(t) << ".ply";
    return s.str();
  };
  if (!a.export_dir.empty()) {
    for (int k = 0; k < a.export_modes; ++k)
      for (double t : ts) files.push_back(a.export_dir + "/" + mode_file(k, t));
    check_outputs(files, a.force);
  }
  const pipeline::StoredPca run = pipeline::pca_in_atlas(a.atlas, a.mean, a.modes);
  const auto& p = run.pca;
  const Eigen::VectorXd ex = p.explained();
  if (a.json) {
    nlohmann::json j;
    j["mean"] = run.mean;
    j["eigenvalues"] = std::vector<double>(p.variance.data(), p.variance.data() + p.variance.size());
    j["explained"] = std::vector<double>(ex.data(), ex.data() + ex.size());
    j["total_variance"] = p.total_variance;
    nlohmann::json sc;
    for (size_t i = 0; i < run.ids.size(); ++i) {
      std::vector<double> row(static_cast<size_t>(p.scores.cols()));
      for (Eigen::Index k = 0; k < p.scores.cols(); ++k) row[static_cast<size_t>(k)] = p.scores(static_cast<Eigen::Index>(i), k);
      sc[run.ids[i]] = row;
    }
    j["scores"] = sc;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "tangent PCA at mean '" << run.mean << "' of " << run.ids.size() << " shapes: " << p.variance.size()
              << " modes, total variance " << p.total_variance << "\n";
    double cum = 0;
    for (Eigen::Index k = 0; k < p.variance.size(); ++k) {
      cum += ex[k];
      std::cout << "  mode " << k + 1 << ": variance " << std::setprecision(6) << p.variance[k] << ", explains "
                << std::setprecision(3) << 100 * ex[k] << "% (cumulative " << 100 * cum << "%)\n" << std::defaultfloat;
    }
    std::cout << "stored the model (/stats/pca, and the statismo-style /model) in " << a.atlas << "\n";
  }
  if (!a.export_dir.empty()) {
    const sphere::Grid g = io::AtlasReader(a.atlas).grid();
    const int k_max = std::min<int>(a.export_modes, static_cast<int>(p.modes.size()));
    for (int k = 0; k < k_max; ++k) {
      std::vector<std::string> names;
      for (double t : ts) names.push_back(mode_file(k, t));
      write_surfaces(a.export_dir, g, pipeline::mode_shapes(a.atlas, k, ts), names);
    }
    (a.json ? std::cerr : std::cout) << "wrote modes 1.." << k_max << " at t = -2..2 standard deviations to " << a.export_dir << "\n";
  }
  return 0;
}

struct SampleArgs {
  std::string atlas, out;
  int n = 5;
  std::uint64_t seed = 1;
  bool json = false, force = false;
};

int run_sample(const SampleArgs& a) {
  std::vector<std::string> names, files;
  for (int i = 0; i < a.n; ++i) {
    char b[32];
    std::snprintf(b, sizeof b, "sample%03d.ply", i);
    names.push_back(b);
    files.push_back(a.out + "/" + b);
  }
  check_outputs(files, a.force);
  const auto shapes = pipeline::sample_shapes(a.atlas, a.n, a.seed);
  write_surfaces(a.out, io::AtlasReader(a.atlas).grid(), shapes, names);
  if (a.json) {
    nlohmann::json j;
    j["samples"] = files;
    j["seed"] = a.seed;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "wrote " << a.n << " shapes drawn from the PCA model (seed " << a.seed << ") to " << a.out << "\n";
  }
  return 0;
}

struct DistancesArgs {
  std::string atlas, out, task;
  std::vector<std::string> shapes, merge;
  int batch = 8, mds = 0, plan = 0;
  bool one_way = false, json = false, force = false, mpi = false;
  bool batch_given = false;
};

// The options each mode of atlas distances does not use: refused, never ignored
void check_distances_mode(const DistancesArgs& a) {
  auto refuse = [](const std::string& mode, std::vector<std::pair<bool, const char*>> opts) {
    for (const auto& [given, name] : opts)
      if (given) throw UsageError(std::string(name) + " is not used with " + mode);
  };
  const int modes = (a.plan > 0) + !a.task.empty() + !a.merge.empty();
  if (modes > 1) throw UsageError("give one of --plan, --task and --merge");
  if (!a.task.empty())
    refuse("--task (the task file names the atlas, its shapes and options)",
           {{!a.atlas.empty(), "an ATLAS"}, {!a.shapes.empty(), "--shapes"}, {a.one_way, "--one-way"},
            {a.batch_given, "--batch"}, {a.mds > 0, "--mds"}, {a.json, "--json"}});
  if (a.plan > 0) refuse("--plan (it writes task files)", {{a.batch_given, "--batch"}, {a.mds > 0, "--mds"}, {a.json, "--json"}});
  if (!a.merge.empty())
    refuse("--merge (the results hold their pairs and options)",
           {{!a.shapes.empty(), "--shapes"}, {a.one_way, "--one-way"}, {a.batch_given, "--batch"}, {a.mds > 0, "--mds"},
            {a.json, "--json"}, {!a.out.empty(), "-o"}});
  if (modes == 0 && !a.out.empty()) throw UsageError("-o is for --plan (a folder) and --task (a result file)");
}

int run_distances(const DistancesArgs& a) {
  const CommandClock clock;
  shape_space::DistanceOptions o;
  o.symmetric = !a.one_way;
  if (a.mpi && (a.plan > 0 || !a.merge.empty() || !a.task.empty()))
    throw UsageError("--mpi computes the missing pairs itself: not with --plan, --task or --merge");
  check_distances_mode(a);
  check_distinct(a.shapes, "--shapes");
  if (!a.task.empty()) {  // run one task of a plan: reads the atlas, writes only the result file
    if (a.out.empty()) throw UsageError("--task needs -o RESULT.json");
    check_outputs({a.out}, a.force);
    const auto task = pipeline::read_distance_task(a.task);
    if (!std::filesystem::exists(task.atlas))
      throw IoError(a.task, "its atlas " + task.atlas +
                                " is not found here (a plan records the atlas's absolute path: run the task where that path "
                                "reaches the atlas)");
    const auto t0 = std::chrono::steady_clock::now();
    pipeline::write_distance_result(a.out, pipeline::run_distance_task(task));
    std::cout << "computed " << task.pairs.size() << " pairs of " << task.atlas << " in " << std::setprecision(3)
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s; wrote " << a.out
              << "\n" << std::defaultfloat;
    return 0;
  }
  if (a.atlas.empty()) throw UsageError("distances needs an atlas (or --task FILE)");
  if (a.plan > 0) {
    if (a.out.empty()) throw UsageError("--plan needs -o DIR");
    const auto tasks = pipeline::plan_distances(a.atlas, a.shapes, o, a.plan);
    std::vector<std::string> files;
    for (size_t k = 0; k < tasks.size(); ++k) {
      char b[32];
      std::snprintf(b, sizeof b, "/task_%03zu.json", k);
      files.push_back(a.out + b);
    }
    check_outputs(files, a.force);
    make_output_dir(a.out);
    size_t pairs = 0;
    for (size_t k = 0; k < tasks.size(); ++k) {
      pipeline::write_distance_task(files[k], tasks[k]);
      pairs += tasks[k].pairs.size();
    }
    std::cout << "planned " << pairs << " missing pairs in " << tasks.size() << " tasks: " << a.out
              << "/task_NNN.json (run each with: atlas distances --task FILE -o RESULT.json; then atlas distances "
              << a.atlas << " --merge RESULT...)\n";
    return 0;
  }
  if (!a.merge.empty()) {
    std::vector<pipeline::DistanceTaskResult> results;
    for (const auto& f : a.merge) results.push_back(pipeline::read_distance_result(f));
    const auto m = pipeline::merge_distances(a.atlas, results);
    std::cout << "merged " << a.merge.size() << " results: " << m.computed << " new pairs, " << m.reused
              << " already stored; /distances holds " << m.matrix.ids.size() << " shapes\n";
    return 0;
  }
  std::optional<Progress> bar;
  const auto show = [&](const pipeline::DistancesProgress& p) {
    if (!bar) bar.emplace("distances", 5.0);
    bar->update(p.done, p.total, "pairs");
  };
  pipeline::StoredDistances run;
  std::optional<cluster::MpiDistances> ranks;  // --mpi: what each rank did
  if (a.mpi) {
    if (!cluster::mpi_available())
      throw UsageError("--mpi: this atlas program was built without MPI (install libopenmpi-dev and rebuild; docs/cluster.md)");
    const cluster::MpiSession session;
    try {
      ranks = cluster::distances_over_mpi(session, a.atlas, a.shapes, o, a.batch,
                                          session.rank() == 0 ? std::function<void(const pipeline::DistancesProgress&)>(show) : nullptr);
    } catch (const cluster::RemoteFailure&) {
      return 1;  // rank 0 reports the error
    }
    if (session.rank() != 0) return 0;  // rank 0 reports the result
    run = ranks->result;
  } else {
    run = pipeline::distances_in_atlas(a.atlas, a.shapes, o, a.batch, show);
  }
  const auto& m = run.matrix;
  if (a.mds > 0 && a.mds >= m.d.rows())
    std::cerr << "note: " << m.d.rows() << " shapes span at most " << std::max<Eigen::Index>(m.d.rows() - 1, 0)
              << " dimensions: MDS coordinates " << std::max<Eigen::Index>(m.d.rows(), 1) << " to " << a.mds
              << " are 0\n";
  if (a.json) {
    nlohmann::json j;
    j["ids"] = m.ids;
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index i = 0; i < m.d.rows(); ++i) {
      std::vector<double> row(static_cast<size_t>(m.d.cols()));
      for (Eigen::Index k = 0; k < m.d.cols(); ++k) row[static_cast<size_t>(k)] = m.d(i, k);
      rows.push_back(row);
    }
    j["matrix"] = rows;
    j["computed"] = run.computed;
    j["reused"] = run.reused;
    j["one_way"] = a.one_way;
    j["seconds"] = run.seconds;
    if (ranks) {
      j["ranks"] = ranks->ranks;
      j["threads_per_rank"] = ranks->threads;
      j["pairs_per_rank"] = ranks->pairs_per_rank;
      j["commits"] = ranks->commits;
    }
    if (a.mds > 0) {
      const Eigen::MatrixXd X = stats::classical_mds(m.d, a.mds);
      nlohmann::json pts = nlohmann::json::array();
      for (Eigen::Index i = 0; i < X.rows(); ++i) {
        std::vector<double> row(static_cast<size_t>(X.cols()));
        for (Eigen::Index c = 0; c < X.cols(); ++c) row[static_cast<size_t>(c)] = X(i, c);
        pts.push_back(row);
      }
      j["mds"] = pts;
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "distances of " << m.ids.size() << " shapes: " << run.computed << " pairs computed, " << run.reused
            << " already stored, " << std::setprecision(3) << run.seconds << " s\n" << std::defaultfloat;
  if (ranks) {
    std::cout << "over MPI: " << ranks->ranks << " ranks x " << ranks->threads << " threads; pairs per rank:";
    for (int c : ranks->pairs_per_rank) std::cout << " " << c;
    std::cout << "; " << ranks->commits << " commits\n";
  }
  std::cout << std::setw(9) << "";
  for (const auto& id : m.ids) std::cout << std::setw(9) << id;
  std::cout << "\n";
  for (Eigen::Index i = 0; i < m.d.rows(); ++i) {
    std::cout << std::setw(9) << m.ids[static_cast<size_t>(i)];
    for (Eigen::Index k = 0; k < m.d.cols(); ++k) std::cout << std::setw(9) << std::fixed << std::setprecision(5) << m.d(i, k);
    std::cout << std::defaultfloat << "\n";
  }
  if (a.mds > 0) {
    const Eigen::MatrixXd X = stats::classical_mds(m.d, a.mds);
    std::cout << "classical MDS in " << a.mds << " dimensions:\n";
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      std::cout << std::setw(9) << m.ids[static_cast<size_t>(i)];
      for (Eigen::Index c = 0; c < X.cols(); ++c) std::cout << std::setw(11) << std::fixed << std::setprecision(5) << X(i, c);
      std::cout << std::defaultfloat << "\n";
    }
  }
  std::cout << "stored /distances in " << a.atlas << "\n";
  std::cout << clock.line({{"distances", run.seconds}});
  return 0;
}

struct ClassifyArgs {
  std::string atlas, mesh, landmarks;
  std::vector<int> k = {1, 3};
  bool loo = false, baseline = false, json = false;
  bool k_given = false;
};

nlohmann::json loo_json(const stats::LooResult& r) {
  nlohmann::json j;
  j["accuracy"] = r.accuracy;
  j["classes"] = r.classes;
  std::vector<std::vector<int>> conf;
  for (Eigen::Index i = 0; i < r.confusion.rows(); ++i) {
    std::vector<int> row;
    for (Eigen::Index c = 0; c < r.confusion.cols(); ++c) row.push_back(r.confusion(i, c));
    conf.push_back(row);
  }
  j["confusion"] = conf;
  j["class_accuracy"] = std::vector<double>(r.class_accuracy.data(), r.class_accuracy.data() + r.class_accuracy.size());
  return j;
}

void print_loo(const std::string& what, int k, const stats::LooResult& r) {
  std::cout << what << (k > 0 ? ", k = " + std::to_string(k) : std::string()) << ": accuracy " << std::setprecision(3) << 100 * r.accuracy << "%\n"
            << std::defaultfloat << "  confusion (rows: true class, columns: predicted)\n  " << std::setw(12) << "";
  for (const auto& c : r.classes) std::cout << std::setw(10) << c;
  std::cout << "\n";
  for (size_t i = 0; i < r.classes.size(); ++i) {
    std::cout << "  " << std::setw(12) << r.classes[i];
    for (size_t c = 0; c < r.classes.size(); ++c) std::cout << std::setw(10) << r.confusion(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c));
    std::cout << "   (" << std::setprecision(3) << 100 * r.class_accuracy[static_cast<Eigen::Index>(i)] << "%)\n" << std::defaultfloat;
  }
}

int run_classify(const ClassifyArgs& a) {
  check_distinct(a.k, "--k");
  if (!a.mesh.empty()) {  // a new mesh, not stored
    if (a.loo) throw UsageError("give a mesh or --loo, not both");
    if (a.landmarks.empty()) throw UsageError("classifying a mesh needs --landmarks FILE");
    if (a.k_given && a.k.size() > 1) throw UsageError("classifying a mesh takes one --k (several are for --loo)");
    if (a.baseline) throw UsageError("--baseline is for --loo (the q-map distance without registration, as a comparison)");
    const int k = a.k.empty() ? 1 : a.k.front();
    const auto c = pipeline::classify_mesh(a.atlas, a.mesh, a.landmarks, k);
    if (a.json) {
      nlohmann::json j;
      j["mesh"] = a.mesh;
      j["k"] = k;
      j["predicted"] = c.predicted;
      nlohmann::json nb = nlohmann::json::array();
      for (size_t i = 0; i < c.neighbours.size(); ++i)
        nb.push_back({{"id", c.neighbours[i].first}, {"label", c.labels[i]}, {"distance", c.neighbours[i].second}});
      j["neighbours"] = nb;
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << a.mesh << ": class " << c.predicted << " (k = " << k << ")\n";
      for (size_t i = 0; i < c.neighbours.size() && i < 5; ++i)
        std::cout << "  " << c.neighbours[i].first << " (" << c.labels[i] << "): " << c.neighbours[i].second << "\n";
    }
    return 0;
  }
  if (!a.loo) throw UsageError("classify needs --loo, or a mesh with --landmarks");
  if (!a.landmarks.empty()) throw UsageError("--landmarks is for a mesh to classify, not for --loo (the atlas's shapes carry theirs)");
  std::vector<std::string> ids, labels;
  {
    const io::AtlasReader r(a.atlas);
    for (const auto& id : pipeline::shapes_of_class(r, ""))
      if (!r.shape(id).label.empty()) ids.push_back(id);
    if (ids.size() < 2) throw IoError(a.atlas, "fewer than 2 labelled, parameterised shapes");
    labels = pipeline::labels_of(r, ids);
  }
  std::optional<Progress> bar;
  const auto run = pipeline::distances_in_atlas(a.atlas, ids, {}, 8, [&](const pipeline::DistancesProgress& p) {
    if (!bar) bar.emplace("distances", 5.0);
    bar->update(p.done, p.total, "pairs");
  });
  const Eigen::MatrixXd Q = a.baseline ? pipeline::q_distance_matrix(io::AtlasReader(a.atlas), ids) : Eigen::MatrixXd();
  nlohmann::json j;
  j["ids"] = ids;
  j["labels"] = labels;
  for (int k : a.k) {
    if (k >= static_cast<int>(ids.size()))
      std::cerr << "atlas: note: --k " << k << " is not below the " << ids.size()
                << " labelled shapes: each vote is of all " << ids.size() - 1 << " others\n";
    const auto r = stats::knn_leave_one_out(run.matrix.d, labels, k);
    if (a.json) j["elastic"][std::to_string(k)] = loo_json(r);
    else print_loo("leave-one-out k-NN, elastic distance", k, r);
    if (a.baseline) {
      const auto b = stats::knn_leave_one_out(Q, labels, k);
      if (a.json) j["q_map_baseline"][std::to_string(k)] = loo_json(b);
      else print_loo("leave-one-out k-NN, q-map L2 distance without registration (baseline)", k, b);
    }
  }
  // nearest class mean, when the atlas holds means of single classes (atlas mean --class C)
  if (!pipeline::class_means(a.atlas).empty()) {
    std::optional<Progress> mbar;
    const auto cm = pipeline::class_mean_distances(a.atlas, ids, {}, [&](int done, int total) {
      if (!mbar) mbar.emplace("distances to the class means", 5.0);
      mbar->update(done, total, "distances");
    });
    const auto r = stats::nearest_mean(cm.d, cm.labels, cm.classes);
    if (a.json) {
      nlohmann::json nm = loo_json(r);
      nm["means"] = cm.means;
      nm["mean_classes"] = cm.classes;
      std::vector<std::vector<double>> rows;
      for (Eigen::Index i = 0; i < cm.d.rows(); ++i) rows.emplace_back(cm.d.row(i).data(), cm.d.row(i).data() + cm.d.cols());
      nm["distances"] = rows;
      j["nearest_mean"] = nm;
    } else {
      std::cout << "nearest class mean (means:";
      for (size_t c = 0; c < cm.means.size(); ++c) std::cout << " " << cm.classes[c] << " = " << cm.means[c];
      std::cout << "; each shape is part of its own class's mean)\n";
      print_loo("nearest class mean, elastic distance", 0, r);
    }
  }
  if (a.json) std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace

Runner add_classify(CLI::App& app) {
  auto args = std::make_shared<ClassifyArgs>();
  auto* sub = app.add_subcommand("classify", "Leave-one-out k-nearest-neighbour classification of the labelled shapes");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("mesh", args->mesh, "A new mesh to classify (not stored; needs --landmarks)");
  sub->add_option("--landmarks", args->landmarks, "The new mesh's landmark file");
  sub->add_flag("--loo", args->loo, "Leave-one-out over the labelled shapes (computes the missing distances)");
  add_list_option(sub, "--k", args->k, "Neighbours (comma separated; default 1,3 for --loo, 1 for a mesh)", int_range(1, 1000));
  sub->add_flag("--baseline", args->baseline, "Also the q-map L2 distance without registration");
  sub->add_flag("--json", args->json, "Accuracy, per-class accuracy and confusion matrices as JSON");
  return [args, sub] {
    args->k_given = sub->get_option("--k")->count() > 0;
    return run_classify(*args);
  };
}

Runner add_distances(CLI::App& app) {
  auto args = std::make_shared<DistancesArgs>();
  auto* sub = app.add_subcommand("distances", "Pairwise shape distances of an atlas (only the missing pairs are computed)");
  sub->add_option("atlas", args->atlas, "Atlas file (not with --task)");
  add_list_option(sub, "--shapes", args->shapes, "The shapes, by id or name (comma separated; default: every parameterised shape)");
  sub->add_option("--plan", args->plan, "Split the missing pairs into this many task files (-o DIR; at most 100000)")->check(int_range(1, 100000));
  sub->add_option("--task", args->task, "Compute one task file of a plan (-o RESULT.json); the atlas is only read");
  sub->add_option("--merge", args->merge, "Store the results of tasks in the atlas");
  sub->add_option("-o,--output", args->out, "The plan's folder, or the task's result file");
  add_force_option(sub, args->force);
  sub->add_option("--batch", args->batch, "Commit after this many pairs per thread")->default_val(8)->check(int_range(1, 100000));
  sub->add_flag("--one-way", args->one_way, "Register B onto A only (half the cost; not symmetric)");
  sub->add_option("--mds", args->mds, "Also a classical MDS embedding in this many dimensions")->check(int_range(1, 100));
  sub->add_flag("--json", args->json, "The matrix with the shape ids as JSON");
  sub->add_flag("--mpi", args->mpi,
                "Compute over the ranks of an MPI job (mpirun -n P atlas distances ATLAS --mpi); rank 0 reads and writes the atlas (docs/cluster.md)");
  return [args, sub] {
    args->batch_given = sub->get_option("--batch")->count() > 0;
    return run_distances(*args);
  };
}

Runner add_mean(CLI::App& app) {
  auto args = std::make_shared<MeanArgs>();
  auto* sub = app.add_subcommand("mean", "Karcher mean of shapes of an atlas (stored under a name)");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("--class", args->label, "The shapes of this class (default: every parameterised shape)");
  add_list_option(sub, "--shapes", args->shapes, "The shapes, by id or name (comma separated)");
  sub->add_option("--name", args->name, "Name of the mean (default: mean)");
  sub->add_option("--max-iterations", args->max_iterations, "Descent steps at most")->default_val(12)->check(int_range(0, 1000));
  sub->add_option("--tolerance", args->tolerance, "Stop when |gradient| <= this x the spread")
      ->default_val(0.1)
      ->check(finite_range(0.0, 1.0));
  sub->add_flag("--serial-shapes", args->serial_shapes, "Log maps one after the other, each on all threads (less memory)");
  sub->add_flag("--json", args->json, "Machine-readable summary on stdout (progress on stderr)");
  return [args] { return run_mean(*args); };
}

Runner add_pca(CLI::App& app) {
  auto args = std::make_shared<PcaArgs>();
  auto* sub = app.add_subcommand("pca", "Tangent PCA at a stored mean (stored as the atlas's model)");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("--mean", args->mean, "Name of the mean (default: mean)");
  sub->add_option("--modes", args->modes, "Modes to keep (default: all)")->check(int_range(0, 100000));
  auto* modes_dir = sub->add_option("--export-modes", args->export_dir, "Write the first modes at -2..2 standard deviations as PLY meshes here");
  auto* count = sub->add_option("--export-count", args->export_modes, "How many modes --export-modes writes (default 3)")->check(int_range(1, 100));
  count->needs(modes_dir);
  sub->add_flag("--json", args->json, "Machine-readable summary (eigenvalues, explained variance, scores by shape)");
  add_force_option(sub, args->force);
  return [args] { return run_pca(*args); };
}

Runner add_sample(CLI::App& app) {
  auto args = std::make_shared<SampleArgs>();
  auto* sub = app.add_subcommand("sample", "Random shapes from the atlas's PCA model, by the exp map at its mean");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("-n", args->n, "How many")->default_val(5)->check(int_range(1, 100000));
  sub->add_option("--seed", args->seed, "Random seed")->default_val(1)->check(seed_value());
  sub->add_option("-o,--output", args->out, "Output folder (sampleNNN.ply)")->required();
  sub->add_flag("--json", args->json, "Machine-readable summary");
  add_force_option(sub, args->force);
  return [args] { return run_sample(*args); };
}

}  // namespace atlas::app

// The study runner (see study.h).
#include "atlas/study/study.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <set>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/class_means.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/pipeline/symmetry_workflow.h"
#include "atlas/stats/classify.h"

namespace atlas::study {
namespace fs = std::filesystem;

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> s = {"validate", "parameterise", "mean",  "pca",      "distances",
                                             "classify", "query",        "symmetry", "report"};
  return s;
}

namespace {

using Clock = std::chrono::steady_clock;

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

struct Runner {
  const StudyConfig& c;
  const std::function<void(const StudyEvent&)>& on_event;
  StudyResult out;
  std::set<std::string> recomputed_means;
  std::set<std::string> skipped_means;  // by the mean stage of this run: fewer than 2 shapes

  void emit(StudyEvent::Kind kind, const std::string& stage, const std::string& message, int done = 0, int total = 0,
            bool detail = false) {
    if (on_event) on_event({kind, stage, message, done, total, detail});
  }
  void note(const std::string& stage, const std::string& m, bool detail = false) {
    emit(StudyEvent::Kind::Note, stage, m, 0, 0, detail);
  }

  void validate() {
    std::string problems;
    int n = 0;
    const int total = static_cast<int>(c.shapes.size() + c.queries.size() + (c.add.template_mesh.empty() ? 0 : 1));
    auto check = [&](const std::string& mesh, const std::string& landmarks) {
      try {
        pipeline::read_mesh_input(mesh, landmarks, c.add.input);
      } catch (const Error& e) {
        problems += std::string("\n  ") + e.what();
      }
      emit(StudyEvent::Kind::Progress, "validate", "", ++n, total);
    };
    for (const auto& s : c.shapes) check(s.mesh, s.landmarks);
    for (const auto& q : c.queries) check(q.mesh, q.landmarks);
    if (!c.add.template_mesh.empty()) check(c.add.template_mesh, c.add.template_landmarks);
    if (!problems.empty()) throw IoError(c.source, "the study's inputs are not usable (nothing was changed):" + problems);
    out.computed["validate"] = n;
  }

  void parameterise() {
    std::error_code ec;
    if (!fs::exists(c.atlas, ec)) {
      io::AtlasWriter::create(c.atlas, sphere::Grid(c.n_theta, c.n_phi));
      note("parameterise", "created " + c.atlas + " (grid " + std::to_string(c.n_theta) + " x " + std::to_string(c.n_phi) + ")");
    } else {
      const sphere::Grid g = io::AtlasReader(c.atlas).grid();
      if (g.n_theta() != c.n_theta || g.n_phi() != c.n_phi)
        throw IoError(c.atlas, "has grid " + std::to_string(g.n_theta()) + " x " + std::to_string(g.n_phi()) +
                                   " but the study asks for " + std::to_string(c.n_theta) + " x " + std::to_string(c.n_phi) +
                                   " (use another atlas file, or the atlas's grid)");
    }
    int done = 0;
    const int total = static_cast<int>(c.shapes.size());
    const pipeline::AddSummary s = pipeline::add_shapes(c.atlas, c.shapes, c.add, [&](const pipeline::AddEvent& e) {
      using K = pipeline::AddEvent::Kind;
      if (e.kind == K::Added || e.kind == K::Skipped || e.kind == K::Failed) {
        emit(StudyEvent::Kind::Progress, "parameterise", "", ++done, total);
        if (e.kind == K::Failed) note("parameterise", "failed: " + e.message);
        if (e.kind == K::Added) note("parameterise", "added " + e.id + " (" + e.item->mesh + ")", true);
      }
      if (e.kind == K::TemplatePrepared) note("parameterise", e.message);
      if (e.kind == K::LandmarksCarried) note("parameterise", e.item->mesh + ": " + e.message, true);
    });
    out.computed["parameterise"] = s.added;
    out.reused["parameterise"] = s.skipped;
    if (s.failed) note("parameterise", std::to_string(s.failed) + " shapes failed and were left out");
    if (s.failed) out.failed["parameterise"] = s.failed;
  }

  void mean() {
    const io::AtlasReader r(c.atlas);
    std::vector<std::pair<std::string, std::vector<std::string>>> wanted;
    if (c.mean_per_class) {
      std::set<std::string> labels;
      for (const auto& id : pipeline::shapes_of_class(r, "")) labels.insert(r.shape(id).label);
      for (const auto& l : labels)
        if (!l.empty() && l != "all") wanted.emplace_back(l, pipeline::shapes_of_class(r, l));
    }
    wanted.emplace_back("all", pipeline::shapes_of_class(r, ""));
    const std::string options = "{\"karcher\": " + pipeline::to_json(c.mean) + ",";
    const auto stored = r.mean_names();
    int reused = 0;
    std::vector<std::pair<std::string, std::vector<std::string>>> todo;
    for (const auto& [name, ids] : wanted) {
      if (ids.size() < 2) {
        note("mean", "mean '" + name + "' skipped: it needs at least 2 shapes");
        skipped_means.insert(name);
        continue;
      }
      if (std::find(stored.begin(), stored.end(), name) != stored.end()) {
        const io::MeanRecord m = r.mean(name);
        if (m.shape_ids == ids && m.options_json.rfind(options, 0) == 0) {
          ++reused;
          note("mean", "mean '" + name + "' is up to date", true);
          continue;
        }
      }
      todo.emplace_back(name, ids);
    }
    // Progress over the whole stage, in log maps: each mean to compute is budgeted one round of
    // its shapes at the start and one per iteration, (max_iterations + 1) x shapes; a mean that
    // converges early gives back what it did not use, one that needs more (rejected trial steps)
    // adds it: the total is exact once every mean is done, and the ETA is the whole stage's
    auto budget = [&](const std::vector<std::string>& ids) { return (c.mean.max_iterations + 1) * static_cast<int>(ids.size()); };
    int total = 0, done = 0;
    for (const auto& t : todo) total += budget(t.second);
    for (const auto& [name, ids] : todo) {
      note("mean", "mean '" + name + "' of " + std::to_string(ids.size()) + " shapes");
      const int planned = budget(ids), m = static_cast<int>(ids.size());
      int used = 0;
      const auto run = pipeline::mean_in_atlas(c.atlas, ids, name, c.mean, [&](const stats::KarcherProgress& p) {
        used = p.log_maps;
        // past its budget (rejected trial steps), a mean is counted to the end of its next round
        const int estimate = used < planned ? planned : (used / m + 1) * m;
        emit(StudyEvent::Kind::Progress, "mean", "mean '" + name + "' iteration " + std::to_string(p.iteration), done + used,
             total - planned + estimate);
      });
      total += used - planned;
      done += used;
      note("mean", "mean '" + name + "': " + stats::to_string(run.result.status) + " after " +
                       std::to_string(run.result.trace.empty() ? 0 : run.result.trace.size() - 1) + " steps");
      recomputed_means.insert(name);
    }
    if (!todo.empty()) emit(StudyEvent::Kind::Progress, "mean", "", done, done);  // the bar ends at the exact total
    const int computed = static_cast<int>(todo.size());
    out.computed["mean"] = computed;
    out.reused["mean"] = reused;
  }

  void pca() {
    {
      const io::AtlasReader r(c.atlas);
      const auto names = r.mean_names();
      const bool stored = std::find(names.begin(), names.end(), c.pca_mean) != names.end();
      if (!stored && skipped_means.count(c.pca_mean)) {
        note("pca", "no PCA: the mean stage skipped mean '" + c.pca_mean + "' (it needs at least 2 shapes)");
        out.computed["pca"] = 0;
        return;
      }
      if (!stored) throw IoError(c.atlas, "no mean named '" + c.pca_mean + "' for the PCA (run the mean stage first)");
      if (r.mean(c.pca_mean).shape_ids.size() < 2) {  // stored by `atlas mean`
        note("pca", "no PCA: mean '" + c.pca_mean + "' is of one shape");
        out.computed["pca"] = 0;
        return;
      }
      if (const auto m = r.pca_model()) {
        const std::string modes = "\"modes\": " + std::to_string(c.pca_modes) + ",";
        if (m->mean_name == c.pca_mean && !recomputed_means.count(c.pca_mean) && m->options_json.find(modes) != std::string::npos) {
          out.reused["pca"] = 1;
          out.computed["pca"] = 0;
          note("pca", "the PCA model at '" + c.pca_mean + "' is up to date", true);
          return;
        }
      }
    }
    const auto run = pipeline::pca_in_atlas(c.atlas, c.pca_mean, c.pca_modes);
    note("pca", std::to_string(run.pca.variance.size()) + " modes at mean '" + c.pca_mean + "'");
    out.computed["pca"] = 1;
  }

  void distances() {
    shape_space::DistanceOptions o;
    const auto run = pipeline::distances_in_atlas(c.atlas, {}, o, c.distances_batch, [&](const pipeline::DistancesProgress& p) {
      emit(StudyEvent::Kind::Progress, "distances", "pairs", p.done, p.total);
    });
    out.computed["distances"] = run.computed;
    out.reused["distances"] = run.reused;
    note("distances", std::to_string(run.computed) + " pairs computed, " + std::to_string(run.reused) + " reused");
  }

  void classify() {
    const io::AtlasReader r(c.atlas);
    const auto ids = pipeline::shapes_of_class(r, "");
    const auto labels = pipeline::labels_of(r, ids);
    const auto run = pipeline::distances_in_atlas(c.atlas, ids, {}, c.distances_batch);  // reuses the stored pairs
    out.computed["classify"] = run.computed;
    out.reused["classify"] = run.reused;
    if (std::set<std::string>(labels.begin(), labels.end()).size() < 2) {
      note("classify", "fewer than 2 classes: nothing to classify");
      return;
    }
    for (int k : c.classify_k) {
      if (k >= static_cast<int>(ids.size())) continue;
      const auto res = stats::knn_leave_one_out(run.matrix.d, labels, k);
      note("classify", "leave-one-out " + std::to_string(k) + "-NN accuracy " + std::to_string(100 * res.accuracy).substr(0, 5) + "%");
    }
  }

  void query() {
    if (c.queries.empty()) {
      note("query", "no queries in the config");
      return;
    }
    // progress over the whole stage in distance units (pipeline::query_in_atlas): each query is
    // budgeted candidates + k + class means; a reused query gives its budget back, a computed one
    // replaces it by what it did
    int budget = 0;
    {
      const io::AtlasReader r(c.atlas);
      const int n = static_cast<int>(pipeline::shapes_of_class(r, "").size());
      budget = n + std::min(c.query.k, n) + (c.query.class_means ? static_cast<int>(pipeline::class_means(c.atlas).size()) : 0);
    }
    int total = budget * static_cast<int>(c.queries.size()), done = 0, failed = 0, right_knn = 0, right_mean = 0, known = 0;
    for (const auto& item : c.queries) {
      int last_done = 0, last_total = budget;
      try {
        pipeline::StoredQuery q = pipeline::query_in_atlas(c.atlas, item, c.query, [&](int d, int t) {
          last_done = d;
          last_total = t;
          emit(StudyEvent::Kind::Progress, "query", item.name, done + d, total - budget + std::max(t, d));
        });
        const io::QueryRecord& rec = q.record;
        std::string line = item.name + ": class " + (rec.predicted.empty() ? "-" : rec.predicted) + " (" +
                           std::to_string(c.query.k) + "-NN)";
        if (!rec.nearest_mean.empty()) line += ", nearest class mean " + rec.nearest_mean;
        if (!item.label.empty()) line += "; known class " + item.label;
        line += "; nearest";
        const io::AtlasReader r(c.atlas);
        for (size_t i = 0; i < rec.nearest.size(); ++i) {
          const io::ShapeRecord s = r.shape(rec.nearest[i]);
          line += (i ? ", " : " ") + s.name + (s.label.empty() ? "" : " (" + s.label + ")") + " " +
                  number(rec.distances[static_cast<Eigen::Index>(i)]);
        }
        note("query", line + (q.computed ? "" : " (up to date)"));
        if (!item.label.empty()) {
          ++known;
          right_knn += rec.predicted == item.label;
          right_mean += rec.nearest_mean == item.label;
        }
        ++(q.computed ? out.computed : out.reused)["query"];
        if (q.computed) {
          total += last_total - budget;
          done += last_done;
        } else {
          total -= budget;
        }
        out.queries.push_back(std::move(q));
      } catch (const io::AtlasBusy&) {
        throw;
      } catch (const io::AtlasWriteError&) {
        throw;
      } catch (const Error& e) {  // a query that fails (its mesh cannot be parameterised) is reported; the others go on
        ++failed;
        total -= budget;
        note("query", "query " + item.name + " failed: " + e.what());
      }
    }
    std::string summary = std::to_string(out.queries.size()) + " queries";
    if (known) {
      summary += "; of the " + std::to_string(known) + " with a known class, " + std::to_string(right_knn) + " predicted right by " +
                 std::to_string(c.query.k) + "-NN";
      if (c.query.class_means) summary += ", " + std::to_string(right_mean) + " by the nearest class mean";
    }
    if (failed) summary += "; " + std::to_string(failed) + " failed";
    if (failed) out.failed["query"] = failed;
    note("query", summary);
  }

  void symmetry() {
    const io::AtlasReader r(c.atlas);
    const auto done = r.symmetry_ids();
    std::vector<std::string> todo;
    for (const auto& id : pipeline::shapes_of_class(r, ""))
      if (std::find(done.begin(), done.end(), id) == done.end()) todo.push_back(id);
    out.reused["symmetry"] = static_cast<int>(done.size());
    out.computed["symmetry"] = static_cast<int>(todo.size());
    if (todo.empty()) return;
    try {
      pipeline::symmetry_in_atlas(c.atlas, todo, {}, true, [&](const pipeline::SymmetryProgress& p) {
        if (!p.stage.empty()) return;  // a stage within a shape
        emit(StudyEvent::Kind::Progress, "symmetry", "shapes", p.done, p.total);
      });
    } catch (const Error& e) {
      // one shape failed: the others one by one (what finished is stored), failures reported
      note("symmetry", std::string("one shape failed (") + e.what() + "); the rest one by one");
      const auto now = io::AtlasReader(c.atlas).symmetry_ids();
      int failed = 0;
      for (const auto& id : todo) {
        if (std::find(now.begin(), now.end(), id) != now.end()) continue;
        try {
          pipeline::symmetry_in_atlas(c.atlas, {id}, {}, true);
        } catch (const Error& e2) {
          ++failed;
          note("symmetry", "shape " + id + " failed: " + e2.what());
        }
      }
      out.computed["symmetry"] -= failed;
      if (failed) out.failed["symmetry"] = failed;
    }
  }

  void report() {
    auto pairs = c.geodesics;
    {
      const io::AtlasReader r(c.atlas);
      const auto ids = pipeline::shapes_of_class(r, "");
      if (pairs.empty() && ids.size() >= 2) {
        std::string a = ids[0], b = ids[1];
        const std::string la = r.shape(ids[0]).label;
        for (const auto& id : ids)
          if (r.shape(id).label != la) {
            b = id;
            break;
          }
        pairs.emplace_back(a, b);
      }
      for (auto& [a, b] : pairs) {
        a = pipeline::resolve_shape(r, a);
        b = pipeline::resolve_shape(r, b);
      }
      std::vector<std::pair<std::string, std::string>> missing;
      const auto keys = r.geodesic_keys();
      for (const auto& [a, b] : pairs) {
        const bool have = std::find(keys.begin(), keys.end(), std::make_pair(a, b)) != keys.end() && !r.geodesic(a, b).path.empty();
        if (have) ++out.reused["report"];
        else missing.emplace_back(a, b);
      }
      pairs = missing;
    }
    for (const auto& [a, b] : pairs) {
      note("report", "geodesic " + a + " - " + b);
      pipeline::geodesic_in_atlas(c.atlas, a, b, {}, true);
    }
    report::ReportOptions ro = c.report;
    ro.knn = c.classify_k;  // the report's k-NN table shows the k the classify stage printed
    const report::ReportSummary s = report::write_study_report(c.atlas, c.report_dir, ro);
    out.report_index = s.index;
    out.computed["report"] = static_cast<int>(pairs.size());
    out.figures = static_cast<int>(s.figures.size());
    note("report", "wrote " + s.index + " with " + std::to_string(s.figures.size()) + " figures");
  }
};

}  // namespace

StudyResult run_study(const StudyConfig& config, const std::function<void(const StudyEvent&)>& on_event) {
  for (const auto& s : config.stages)
    if (std::find(stage_names().begin(), stage_names().end(), s) == stage_names().end())
      throw InvalidArgument("run_study: unknown stage '" + s + "'");
  for (int k : config.classify_k)  // checked before any work, not when the classify stage comes
    if (k < 1) throw InvalidArgument("run_study: classify_k must be >= 1 (got " + std::to_string(k) + ")");
  Runner run{config, on_event, {}, {}, {}};
  for (const auto& stage : stage_names()) {
    if (std::find(config.stages.begin(), config.stages.end(), stage) == config.stages.end()) continue;
    run.emit(StudyEvent::Kind::StageStart, stage, "");
    const auto t0 = Clock::now();
    if (stage == "validate") run.validate();
    else if (stage == "parameterise") run.parameterise();
    else if (stage == "mean") run.mean();
    else if (stage == "pca") run.pca();
    else if (stage == "distances") run.distances();
    else if (stage == "classify") run.classify();
    else if (stage == "query") run.query();
    else if (stage == "symmetry") run.symmetry();
    else if (stage == "report") run.report();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    run.out.seconds[stage] = s;
    run.emit(StudyEvent::Kind::StageEnd, stage, "");
  }
  return run.out;
}

}  // namespace atlas::study

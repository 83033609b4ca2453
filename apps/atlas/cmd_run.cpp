// atlas run CONFIG.yaml: a study described in one file (docs/config.md), run stage by stage.
#include <glob.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <tuple>
#include <yaml-cpp/yaml.h>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/study/study.h"
#include "commands.h"
#include "progress.h"

namespace atlas::app {
namespace {
namespace fs = std::filesystem;

// One clear message naming the config file, the line and the key.
[[noreturn]] void fail(const std::string& file, const YAML::Node& n, const std::string& key, const std::string& problem) {
  const int line = n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
  throw IoError(file, (line ? "line " + std::to_string(line) + ": " : std::string()) + "'" + key + "': " + problem);
}

void check_keys(const std::string& file, const YAML::Node& map, const std::string& where, const std::set<std::string>& known) {
  if (!map.IsMap()) fail(file, map, where, "expected a mapping (key: value lines)");
  std::set<std::string> seen;  // yaml-cpp keeps one of two equal keys silently
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (!seen.insert(k).second) fail(file, kv.first, where.empty() ? k : where + "." + k, "given twice");
    if (!known.count(k)) {
      std::string list;
      for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
      fail(file, kv.first, where.empty() ? k : where + "." + k, "unknown key (known here: " + list + ")");
    }
  }
}

template <class T>
T get(const std::string& file, const YAML::Node& map, const std::string& key, const std::string& where, const char* type, T fallback) {
  const YAML::Node n = map[key];
  if (!n) return fallback;
  // an empty value (`key:`, `~`, `null`) is not the string "null": say so rather than use it
  if (n.IsNull()) fail(file, n, where.empty() ? key : where + "." + key, std::string("empty: expected ") + type + " (or leave the key out)");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(file, n, where.empty() ? key : where + "." + key, std::string("expected ") + type);
  }
}

std::string resolve(const fs::path& base, const std::string& p) { return fs::path(p).is_absolute() ? p : (base / p).lexically_normal().string(); }

// One mesh of a `shapes` or `queries` list, with the node and key it came from (for messages).
struct MeshEntry {
  std::string mesh, landmarks, label, name, where;
  YAML::Node node;
};

// A list of {mesh, landmarks, label, name} or {glob, landmarks, label, name} entries; {stem} in
// `landmarks` and `name` is each mesh's file stem (a glob's name must have it when the glob
// matches more than one mesh). Missing files and globs that match nothing are errors.
std::vector<MeshEntry> read_mesh_list(const std::string& file, const YAML::Node& root, const std::string& key, const fs::path& base,
                                      bool need_landmarks) {
  std::vector<MeshEntry> out;
  const YAML::Node sh = root[key];
  if (!sh) return out;
  if (!sh.IsSequence()) fail(file, sh, key, "expected a list of {mesh, landmarks, label} or {glob, landmarks, label}");
  for (size_t i = 0; i < sh.size(); ++i) {
    const YAML::Node e = sh[i];
    const std::string where = key + "[" + std::to_string(i) + "]";
    check_keys(file, e, where, {"mesh", "glob", "landmarks", "label", "name"});
    const std::string label = get<std::string>(file, e, "label", where, "a string", "");
    const std::string lm = get<std::string>(file, e, "landmarks", where, "a file name or pattern", "");
    if (need_landmarks && lm.empty()) fail(file, e, where + ".landmarks", "missing (each of '" + key + "' needs its landmark file)");
    std::vector<std::string> meshes;
    if (e["mesh"] && e["glob"]) fail(file, e, where, "give either 'mesh' or 'glob', not both");
    if (e["mesh"]) {
      meshes.push_back(resolve(base, get<std::string>(file, e, "mesh", where, "a file name", "")));
      if (fs::is_directory(meshes.back())) fail(file, e["mesh"], where + ".mesh", meshes.back() + " is a directory, not a mesh file");
      if (!fs::is_regular_file(meshes.back())) fail(file, e["mesh"], where + ".mesh", "no such file " + meshes.back());
    } else if (e["glob"]) {
      const std::string pattern = resolve(base, get<std::string>(file, e, "glob", where, "a pattern", ""));
      glob_t gl{};
      if (::glob(pattern.c_str(), 0, nullptr, &gl) == 0)
        for (size_t k = 0; k < gl.gl_pathc; ++k) meshes.emplace_back(gl.gl_pathv[k]);
      ::globfree(&gl);
      if (meshes.empty()) fail(file, e["glob"], where + ".glob", "matches no file (" + pattern + ")");
    } else {
      fail(file, e, where, "needs 'mesh' or 'glob'");
    }
    const std::string name = e["name"] ? get<std::string>(file, e, "name", where, "a string", "") : "";
    if (e["name"] && name.empty()) fail(file, e["name"], where + ".name", "empty (leave it out for the file's stem)");
    if (const std::string problem = pipeline::shape_name_problem(name); !problem.empty())
      fail(file, e["name"], where + ".name", "'" + name + "' " + problem);
    if (meshes.size() > 1 && !name.empty() && name.find("{stem}") == std::string::npos)
      fail(file, e["name"], where + ".name",
           "the glob matches " + std::to_string(meshes.size()) + " meshes, so the name needs {stem} (e.g. '" + name + "_{stem}')");
    auto with_stem = [](std::string text, const std::string& mesh) {
      for (size_t p; (p = text.find("{stem}")) != std::string::npos;) text.replace(p, 6, fs::path(mesh).stem().string());
      return text;
    };
    for (const auto& m : meshes) {
      MeshEntry item{m, "", label, with_stem(name, m), where, e};
      if (!lm.empty()) {
        item.landmarks = resolve(base, with_stem(lm, m));
        if (!fs::is_regular_file(item.landmarks))
          fail(file, e["landmarks"], where + ".landmarks", "no such file " + item.landmarks + " (for " + m + ")");
      }
      out.push_back(item);
    }
  }
  return out;
}

study::StudyConfig read_config(const std::string& file) {
  if (fs::is_directory(file)) throw IoError(file, "is a directory, not a config file");
  if (!fs::is_regular_file(file)) throw IoError(file, "no such config file");
  YAML::Node root;
  try {
    const std::vector<YAML::Node> docs = YAML::LoadAllFromFile(file);
    if (docs.size() > 1) throw IoError(file, "holds " + std::to_string(docs.size()) + " YAML documents (--- lines); a config is one");
    if (!docs.empty()) root = docs.front();
  } catch (const YAML::ParserException& e) {
    throw IoError(file, "line " + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw IoError(file, "expected a mapping of keys (atlas, grid, shapes, stages, ...)");
  check_keys(file, root, "",
             {"atlas", "grid", "shapes", "layout", "embedding_starts", "auto_landmarks", "stages", "mean", "pca", "distances",
              "classify", "queries", "query", "report"});
  const fs::path base = fs::absolute(fs::path(file)).parent_path();
  study::StudyConfig c;
  c.source = file;
  if (!root["atlas"]) throw IoError(file, "'atlas': missing (the atlas file to build or use)");
  c.atlas = resolve(base, get<std::string>(file, root, "atlas", "", "a file name", ""));
  if (const YAML::Node g = root["grid"]) {
    if (!g.IsSequence() || g.size() != 2) fail(file, g, "grid", "expected [n_theta, n_phi]");
    try {
      c.n_theta = g[0].as<int>();
      c.n_phi = g[1].as<int>();
    } catch (const YAML::Exception&) {
      fail(file, g, "grid", "expected two integers [n_theta, n_phi]");
    }
    if (c.n_theta < 6 || c.n_phi < 12 || c.n_phi % 2) fail(file, g, "grid", "n_theta >= 6 and an even n_phi >= 12 are needed");
    if (c.n_theta > 4096 || c.n_phi > 8192) fail(file, g, "grid", "at most [4096, 8192] (as atlas init takes)");
  }
  if (const YAML::Node st = root["stages"]) {
    if (!st.IsSequence()) fail(file, st, "stages", "expected a list of stages");
    for (const auto& s : st) {
      const std::string name = s.as<std::string>();
      const auto& all = study::stage_names();
      if (std::find(all.begin(), all.end(), name) == all.end()) {
        std::string list;
        for (const auto& x : all) list += (list.empty() ? "" : ", ") + x;
        fail(file, s, "stages", "unknown stage '" + name + "' (stages: " + list + ")");
      }
      if (std::find(c.stages.begin(), c.stages.end(), name) != c.stages.end())
        fail(file, s, "stages", "'" + name + "' given twice");
      c.stages.push_back(name);
    }
    if (c.stages.empty()) fail(file, st, "stages", "empty (leave 'stages' out to run every stage)");
  } else {
    c.stages = study::stage_names();
  }
  for (const MeshEntry& e : read_mesh_list(file, root, "shapes", base, false)) {
    pipeline::AddItem item;
    item.mesh = e.mesh;
    item.landmarks = e.landmarks;
    item.label = e.label;
    item.name = e.name;
    c.shapes.push_back(item);
  }
  if (const YAML::Node l = root["layout"]) {  // which new shape sets the layout of an atlas without one
    const std::string v = get<std::string>(file, root, "layout", "", "first or typical", "");
    if (v != "first" && v != "typical") fail(file, l, "layout", "expected first or typical, not '" + v + "'");
    c.add.typical_layout = v == "typical";
  }
  if (const YAML::Node es = root["embedding_starts"]) {  // param::ParamOptions::embedding_starts
    const int n = get<int>(file, root, "embedding_starts", "", "an integer", c.add.param.embedding_starts);
    if (n < 1 || n > param::EmbedOptions::kMaxStart + 1)
      fail(file, es, "embedding_starts", "must be 1 to " + std::to_string(param::EmbedOptions::kMaxStart + 1));
    c.add.param.embedding_starts = n;
  }
  if (const YAML::Node al = root["auto_landmarks"]) {  // the template mode: shapes without landmarks get them by matching
    check_keys(file, al, "auto_landmarks", {"template", "landmarks"});
    c.add.template_mesh = resolve(base, get<std::string>(file, al, "template", "auto_landmarks", "a mesh file", ""));
    c.add.template_landmarks = resolve(base, get<std::string>(file, al, "landmarks", "auto_landmarks", "a landmark file", ""));
    if (!al["template"] || !fs::is_regular_file(c.add.template_mesh))
      fail(file, al, "auto_landmarks.template", al["template"] ? "no such file " + c.add.template_mesh : "missing (the template's mesh)");
    if (!al["landmarks"] || !fs::is_regular_file(c.add.template_landmarks))
      fail(file, al, "auto_landmarks.landmarks",
           al["landmarks"] ? "no such file " + c.add.template_landmarks : "missing (the template's landmark file)");
  }
  std::map<std::string, std::string> query_names;  // name -> where it was given
  for (const MeshEntry& e : read_mesh_list(file, root, "queries", base, true)) {
    pipeline::QueryItem item{e.name.empty() ? fs::path(e.mesh).stem().string() : e.name, e.mesh, e.landmarks, e.label};
    const YAML::Node at = e.node["name"] ? e.node["name"] : e.node;
    if (item.name.empty() || item.name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.") !=
                                 std::string::npos)
      fail(file, at, e.where + ".name", "'" + item.name + "' is not a usable query name (letters, digits, '_', '-', '.')");
    if (query_names.count(item.name))
      fail(file, at, e.where + ".name",
           "'" + item.name + "' is already the name of a query in " + query_names[item.name] + " (give each query a name)");
    query_names[item.name] = e.where;
    c.queries.push_back(item);
  }
  if (const YAML::Node m = root["mean"]) {
    check_keys(file, m, "mean", {"per_class", "max_iterations", "tolerance"});
    c.mean_per_class = get<bool>(file, m, "per_class", "mean", "true or false", c.mean_per_class);
    c.mean.max_iterations = get<int>(file, m, "max_iterations", "mean", "an integer", c.mean.max_iterations);
    c.mean.tolerance = get<double>(file, m, "tolerance", "mean", "a number", c.mean.tolerance);
    if (c.mean.max_iterations < 0) fail(file, m["max_iterations"], "mean.max_iterations", "must be >= 0");
    if (!(c.mean.tolerance >= 0) || !std::isfinite(c.mean.tolerance))
      fail(file, m["tolerance"], "mean.tolerance", "must be a finite number >= 0");
  }
  if (const YAML::Node p = root["pca"]) {
    check_keys(file, p, "pca", {"mean", "modes"});
    c.pca_mean = get<std::string>(file, p, "mean", "pca", "a mean name", c.pca_mean);
    c.pca_modes = get<int>(file, p, "modes", "pca", "an integer", c.pca_modes);
    if (c.pca_modes < 1) fail(file, p["modes"], "pca.modes", "must be >= 1");
  }
  if (const YAML::Node d = root["distances"]) {
    check_keys(file, d, "distances", {"batch"});
    c.distances_batch = get<int>(file, d, "batch", "distances", "an integer", c.distances_batch);
    if (c.distances_batch < 1) fail(file, d["batch"], "distances.batch", "must be >= 1");
  }
  if (const YAML::Node k = root["classify"]) {
    check_keys(file, k, "classify", {"k"});
    c.classify_k = get<std::vector<int>>(file, k, "k", "classify", "a list of integers", c.classify_k);
    if (c.classify_k.empty()) fail(file, k["k"], "classify.k", "must list at least one k");
    for (int v : c.classify_k)
      if (v < 1) fail(file, k["k"], "classify.k", "every k must be >= 1 (got " + std::to_string(v) + ")");
  }
  if (const YAML::Node q = root["query"]) {
    check_keys(file, q, "query", {"k", "class_means"});
    c.query.k = get<int>(file, q, "k", "query", "an integer", c.query.k);
    if (c.query.k < 1) fail(file, q["k"], "query.k", "must be >= 1");
    c.query.class_means = get<bool>(file, q, "class_means", "query", "true or false", c.query.class_means);
  }
  if (const YAML::Node r = root["report"]) {
    check_keys(file, r, "report", {"dir", "title", "modes", "frame", "geodesics", "azimuth", "elevation", "interactive"});
    if (const YAML::Node gs = r["geodesics"]) {
      if (!gs.IsSequence()) fail(file, gs, "report.geodesics", "expected a list of [shape, shape] pairs");
      for (const auto& p : gs) {
        if (!p.IsSequence() || p.size() != 2) fail(file, p, "report.geodesics", "expected [shape, shape] (ids or names)");
        c.geodesics.emplace_back(p[0].as<std::string>(), p[1].as<std::string>());
      }
    }
    c.report_dir = get<std::string>(file, r, "dir", "report", "a folder name", c.report_dir);
    c.report.title = get<std::string>(file, r, "title", "report", "a string", c.report.title);
    c.report.modes = get<int>(file, r, "modes", "report", "an integer", c.report.modes);
    if (c.report.modes < 0 || c.report.modes > 50) fail(file, r["modes"], "report.modes", "must be 0 to 50");
    c.report.interactive = get<bool>(file, r, "interactive", "report", "true or false", c.report.interactive);
    c.report.camera.frame = get<int>(file, r, "frame", "report", "an integer (pixels)", c.report.camera.frame);
    if (c.report.camera.frame < 32 || c.report.camera.frame > 1024) fail(file, r["frame"], "report.frame", "must be 32 to 1024");
    const double deg = 3.14159265358979323846 / 180;
    const double az = get<double>(file, r, "azimuth", "report", "a number (degrees)", -90.0);
    const double el = get<double>(file, r, "elevation", "report", "a number (degrees)", 20.0);
    c.report.camera = report::camera_from(az * deg, el * deg, c.report.camera.frame);
  }
  c.report_dir = resolve(base, c.report_dir);
  if (std::find(c.stages.begin(), c.stages.end(), "report") != c.stages.end()) {
    // the report's folder is made when the report stage comes, after the work: its path is checked now
    try {
      check_outputs({c.report_dir + "/index.html"}, true);
    } catch (const IoError& e) {
      fail(file, root["report"] && root["report"]["dir"] ? root["report"]["dir"] : root, "report.dir", e.what());
    }
  }
  const bool adds = std::find(c.stages.begin(), c.stages.end(), "parameterise") != c.stages.end();
  if (adds && c.shapes.empty()) throw IoError(file, "'shapes': the parameterise stage needs shapes");
  if (c.queries.empty() && root["stages"] && std::find(c.stages.begin(), c.stages.end(), "query") != c.stages.end())
    fail(file, root["stages"], "stages", "the query stage needs 'queries' (a list of {mesh, landmarks, name, label})");
  return c;
}

struct RunArgs {
  std::string config;
  bool quiet = false, verbose = false;
};

int run_run(const RunArgs& a) {
  const study::StudyConfig c = read_config(a.config);  // every config error before any work
  if (!a.quiet)
    std::cout << "study " << a.config << ": " << c.shapes.size() << " shapes, atlas " << c.atlas << ", stages";
  if (!a.quiet) {
    for (const auto& s : c.stages) std::cout << " " << s;
    std::cout << "\n";
  }
  std::unique_ptr<Progress> bar;
  std::string bar_key;  // the stage of the bar; repeated events are not printed twice
  std::tuple<std::string, int, int> last;
  const auto t0 = std::chrono::steady_clock::now();
  const study::StudyResult r = study::run_study(c, [&](const study::StudyEvent& e) {
    using K = study::StudyEvent::Kind;
    if (a.quiet) return;
    if (e.kind == K::StageStart) {
      std::cout << "== " << e.stage << "\n" << std::flush;
      bar.reset();
    } else if (e.kind == K::Progress && e.total > 0) {
      // one bar per stage (its rate and ETA over the whole stage); the message is its note
      if (std::tuple<std::string, int, int>(e.stage + " " + e.message, e.done, e.total) == last) return;
      last = {e.stage + " " + e.message, e.done, e.total};
      if (!bar || e.stage != bar_key) bar = std::make_unique<Progress>(e.stage, 10.0);
      bar_key = e.stage;
      bar->update(e.done, e.total, e.message);
    } else if (e.kind == K::Note && (!e.detail || a.verbose)) {
      std::cout << "   " << e.message << "\n" << std::flush;
    }
  });
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << std::left << std::setw(14) << "stage" << std::right << std::setw(10) << "computed" << std::setw(10) << "reused"
            << std::setw(10) << "seconds" << "\n";
  double parts = 0;
  for (const auto& s : c.stages) {
    const auto comp = r.computed.count(s) ? r.computed.at(s) : 0, reuse = r.reused.count(s) ? r.reused.at(s) : 0;
    const double sec = r.seconds.count(s) ? r.seconds.at(s) : 0;
    parts += sec;
    std::cout << std::left << std::setw(14) << s << std::right << std::setw(10) << comp << std::setw(10) << reuse
              << std::setw(10) << std::fixed << std::setprecision(1) << sec << "\n";
  }
  std::cout << std::left << std::setw(14) << "total" << std::right << std::setw(30) << std::fixed << std::setprecision(1) << total
            << " (stages " << parts << ")\n";
  if (!r.queries.empty()) {  // one line: each query's predicted class (and its known class where it differs)
    std::cout << "queries:";
    for (size_t i = 0; i < r.queries.size(); ++i) {
      const io::QueryRecord& q = r.queries[i].record;
      std::cout << (i ? ", " : " ") << q.name << " -> " << (q.predicted.empty() ? "-" : q.predicted);
      if (!q.nearest_mean.empty() && q.nearest_mean != q.predicted) std::cout << " (nearest mean " << q.nearest_mean << ")";
      if (!q.label.empty() && q.label != q.predicted) std::cout << " (known " << q.label << ")";
    }
    std::cout << "\n";
  }
  if (!r.report_index.empty()) std::cout << "report: " << r.report_index << " (" << r.figures << " figures)\n";
  if (!r.failed.empty()) {  // the study went on without them, but it is not what the config asked for
    std::string what;
    for (const auto& [stage, n] : r.failed) what += (what.empty() ? "" : ", ") + stage + " " + std::to_string(n);
    std::cerr << "atlas: error: " << a.config << ": some entries failed and were left out (" << what
              << "; the reasons are above); the rest is stored\n";
    return 1;
  }
  return 0;
}

}  // namespace

Runner add_run(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand("run", "Run a study described in a YAML config (docs/config.md); re-running resumes");
  sub->add_option("config", args->config, "Study config (.yaml)")->required();
  auto* quiet = sub->add_flag("-q,--quiet", args->quiet, "Print only the final table");
  auto* verbose = sub->add_flag("-v,--verbose", args->verbose, "Print every entry computed or reused");
  quiet->excludes(verbose);
  return [args] { return run_run(*args); };
}

}  // namespace atlas::app

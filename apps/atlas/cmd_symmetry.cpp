// atlas symmetry: asymmetry of shapes of an atlas against their mirror images, and their
// symmetrised shapes (docs/statistics.md, "Symmetry").
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/grid_export.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/pipeline/symmetry_workflow.h"
#include "commands.h"
#include "timing.h"
#include "progress.h"

namespace atlas::app {
namespace {

struct SymmetryArgs {
  std::string atlas, shape, export_dir;
  bool all = false, store = false, json = false, force = false, plain_embedding = false;
  int rounds = shape_space::SymmetryOptions{}.symmetrise_rounds;
  double max_mirror_gap = param::SymmetrizeOptions{}.max_mirror_gap;
  int symmetrise_iterations = param::SymmetrizeOptions{}.total_untangle_iterations;
  int pull_sweeps = param::SymmetrizeOptions{}.pull_sweeps;
};

// The files --export writes for one shape: the shape, its registered mirror image, the midpoint.
std::vector<std::string> export_files(const std::string& dir, const std::string& id) {
  return {dir + "/" + id + ".ply", dir + "/" + id + "_mirror.ply", dir + "/" + id + "_symmetrised.ply"};
}

int run_symmetry(const SymmetryArgs& a) {
  const CommandClock clock;
  if (a.all == !a.shape.empty()) throw UsageError(a.all ? "give a SHAPE or --all, not both" : "give a SHAPE (id or name) or --all");
  std::vector<std::string> ids;
  sphere::Grid grid;
  {
    const io::AtlasReader r(a.atlas);
    ids = a.all ? pipeline::shapes_of_class(r, "") : std::vector<std::string>{pipeline::resolve_shape(r, a.shape)};
    grid = r.grid();
    auto st = r.standard_landmarks();
    if (st && st->positions.rows() > 0 && st->mirror_pairs.empty())
      std::cerr << "atlas: warning: the atlas's landmarks have no left/right pairs (`pair A B` lines): every landmark is "
                   "taken to lie on the plane of symmetry\n";
  }
  std::vector<std::string> files;
  if (!a.export_dir.empty()) {
    for (const auto& id : ids)
      for (const auto& f : export_files(a.export_dir, id)) files.push_back(f);
    check_outputs(files, a.force);
  }
  std::optional<Progress> bar;
  const double t_call = clock.elapsed();
  shape_space::SymmetryOptions so;
  so.symmetrise_rounds = a.rounds;
  pipeline::SymmetryRun run;
  run.symmetric_embedding = !a.plain_embedding;
  run.symmetrize.max_mirror_gap = a.max_mirror_gap;
  run.symmetrize.total_untangle_iterations = a.symmetrise_iterations;
  run.symmetrize.pull_sweeps = a.pull_sweeps;
  const auto runs = pipeline::symmetry_in_atlas(
      a.atlas, ids, so, a.store,
      [&](const pipeline::SymmetryProgress& p) {
        if (!a.all) {  // one shape: say what its long stages are
          if (!p.stage.empty()) std::cerr << "atlas: " << p.last->id << ": " << p.stage << "\n";
          return;
        }
        if (!p.stage.empty()) return;
        if (!bar) bar.emplace("symmetry", 5.0);
        bar->update(p.done, p.total, "shapes");
      },
      run);
  const double analysis = clock.elapsed() - t_call;  // wall time: the shapes run in parallel
  if (!a.export_dir.empty()) {
    make_output_dir(a.export_dir);
    for (const auto& s : runs)
      pipeline::write_surfaces(grid, {s.result.distance.path.path.front(),
                                      s.result.distance.registration.registered, s.result.symmetrised},
                               export_files(a.export_dir, s.id));
  }
  auto entry = [](const pipeline::StoredSymmetry& s) {
    return nlohmann::json{{"id", s.id},
                          {"name", s.name},
                          {"asymmetry", s.result.asymmetry},
                          {"chord", s.result.chord},
                          {"registration_energy", s.result.distance.registration.final_energy},
                          {"path_status", geodesic::to_string(s.result.distance.path.status)},
                          {"resampled", s.result.resampled},
                          {"rounds", s.result.rounds},
                          {"scored_round", s.result.scored_round},
                          {"symmetric_embedding", s.symmetric_embedding},
                          {"embedding_asymmetry", s.embedding_asymmetry},
                          {"mirror_gap", s.mirror_gap},
                          {"embedding_seconds", s.embedding_seconds},
                          {"seconds", s.seconds}};
  };
  if (a.json) {
    nlohmann::json j;
    if (a.all) {
      j["shapes"] = nlohmann::json::array();
      for (const auto& s : runs) j["shapes"].push_back(entry(s));
    } else {
      j = entry(runs.front());
    }
    j["stored"] = a.store;
    if (!files.empty()) j["exported"] = files;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  for (const auto& s : runs)
    std::cout << s.id << " (" << s.name << "): asymmetry " << std::setprecision(4) << s.result.asymmetry << " (chord "
              << s.result.chord << ")" << (s.result.resampled ? ", layout not mirror-symmetric: mirror image resampled" : "")
              << (s.symmetric_embedding ? ", on the symmetrised embedding" : "")
              << ", " << std::setprecision(3) << s.seconds << " s\n"
              << std::defaultfloat;
  if (a.store) std::cout << "stored /symmetry/ID (score and symmetrised shape) for " << runs.size() << " shapes in " << a.atlas << "\n";
  if (!files.empty())
    std::cout << "wrote ID.ply, ID_mirror.ply (registered mirror image) and ID_symmetrised.ply (geodesic midpoint) to "
              << a.export_dir << "\n";
  std::cout << clock.line({{"reading, scores and store", analysis}});
  return 0;
}

}  // namespace

Runner add_symmetry(CLI::App& app) {
  auto args = std::make_shared<SymmetryArgs>();
  auto* sub = app.add_subcommand("symmetry", "Asymmetry of a shape (distance to its mirror image) and its symmetrised shape");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("shape", args->shape, "The shape, by id or name");
  sub->add_flag("--all", args->all, "Every parameterised shape");
  sub->add_flag("--store", args->store, "Store the score and the symmetrised shape in the atlas (/symmetry/ID)");
  sub->add_option("--export", args->export_dir, "Write ID.ply, ID_mirror.ply and ID_symmetrised.ply here");
  sub->add_option("--rounds", args->rounds,
                  "Rounds that make the shape's parameterisation mirror-symmetric before the score (0 = none; each costs "
                  "one registration)")
      ->check(int_range(0, 20))
      ->capture_default_str();
  sub->add_flag("--plain-embedding", args->plain_embedding,
                "Score the stored parameterisation only (no mirror-symmetric embedding of the mesh)");
  sub->add_option("--max-mirror-gap", args->max_mirror_gap,
                  "Make the mirror-symmetric embedding only for meshes whose mirror gap (mean distance of a reflected "
                  "vertex to the mesh, over the bounding-box diagonal) is at most this (0-1; default: every mesh); saves "
                  "its cost (10-34 s on articulated TOSCA meshes) where the gap is larger")
      ->check(finite_range(0.0, 1.0));
  sub->add_option("--symmetrise-iterations", args->symmetrise_iterations,
                  "Budget of the mirror-symmetric embedding: untangling iterations in all, after which its steps stop "
                  "(more: closer to symmetric on nearly symmetric meshes, and slower)")
      ->check(int_range(0, param::kMaxUntangleBudget))
      ->capture_default_str();
  sub->add_option("--pull-sweeps", args->pull_sweeps,
                  "Where the mirror-symmetric embedding's steps stop short on a nearly symmetric mesh (mirror gap at most "
                  "0.01), relaxation sweeps of its pull towards the mirror before it tries them again (0: the steps alone)")
      ->check(int_range(0, param::kMaxPullSweeps))
      ->capture_default_str();
  sub->add_flag("--json", args->json, "Machine-readable summary on stdout (progress on stderr)");
  add_force_option(sub, args->force);
  return [args] { return run_symmetry(*args); };
}

}  // namespace atlas::app

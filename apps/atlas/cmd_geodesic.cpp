// atlas geodesic A B [options]                        two grid-surface files
// atlas geodesic ATLAS --fixed ID --moving ID          two parameterised shapes of an atlas (stored)
#include <chrono>
#include <iomanip>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/grid_export.h"
#include "atlas/pipeline/grid_inputs.h"
#include "atlas/shape_space/shape_distance.h"
#include "commands.h"
#include "timing.h"

namespace atlas::app {
namespace {

struct GeodesicArgs {
  std::string a, b, fixed, moving, export_dir;
  std::vector<std::string> landmarks;
  std::vector<int> grid;
  int steps = 8;
  bool one_way = false, store_path = false, force = false, json = false;
};

shape_space::DistanceOptions distance_options(const GeodesicArgs& a) {
  shape_space::DistanceOptions o;
  o.symmetric = !a.one_way;
  if (a.steps < 2 || a.steps > 64) throw UsageError("--steps must be in [2, 64]");
  const int coarse_t = std::max(2, a.steps / 2);
  o.path.levels = {{coarse_t, 4, 3, 150}, {a.steps, 8, 3, 150}, {a.steps, 8, 1, 60}};
  return o;
}

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// --json: the figures with every digit (17 significant), for scripts and for the Python package's
// round-trip tests
void print_json(const shape_space::DistanceResult& r, bool symmetric, const std::string& a, const std::string& b) {
  nlohmann::json j;
  j["a"] = a;
  j["b"] = b;
  j["distance"] = r.distance;
  j["symmetric"] = symmetric;
  j["flipped"] = r.flipped;
  j["registration_energy"] = r.registration.final_energy;
  j["path_energy"] = r.path.energy;
  j["speed_ratio"] = r.path.speed_ratio();
  j["chord"] = r.path.chord;
  j["path_status"] = geodesic::to_string(r.path.status);
  if (symmetric) {  // the two directions' lengths the choice was made on (B onto A, A onto B)
    j["choice_length"] = r.choice_length;
    j["reverse_choice_length"] = r.reverse_choice_length;
  }
  j["seconds"] = r.seconds;
  std::cout << j.dump(2) << "\n";
}

void print(const shape_space::DistanceResult& r, bool symmetric) {
  const auto& p = r.path;
  std::cout << std::setprecision(6) << "distance " << r.distance << "\n"
            << "  linear path length " << p.linear_length << ", chord " << p.chord << ", E/length^2 "
            << p.speed_ratio() << "\n"
            << "  registration: E " << r.registration.final_energy << (r.flipped ? " (A registered onto B)" : "")
            << ", " << r.registration.iterations << " steps, " << r.registration.seconds << " s\n";
  if (symmetric)
    std::cout << "  reverse registration (not kept): E " << r.reverse_energy << ", " << r.reverse_registration_seconds
              << " s\n"
              << "  direction choice: lengths " << r.choice_length << " (B onto A) and " << r.reverse_choice_length
              << " (A onto B) after the coarse levels and a few iterations of the last, " << r.choice_seconds << " s\n";
  std::cout << "  path: T = " << p.path.size() - 1 << ", " << p.iterations << " L-BFGS iterations, "
            << geodesic::to_string(p.status) << ", " << p.seconds << " s\n"
            << "  min area factor along the path " << p.min_area_factor << " (linear path "
            << p.linear_min_area_factor << ")\n";
}

// The whole command's wall time and its parts (they add up to it, up to the printing itself).
std::vector<std::pair<std::string, double>> time_parts(const std::string& input_name, double input,
                                                      const shape_space::DistanceResult& r, double output) {
  return {{input_name, input},
          {"registrations", r.registration_seconds},
          {"direction choice", r.choice_seconds},
          {"path", r.path.seconds},
          {"export", output}};
}

// `out`: stdout, or stderr when stdout carries JSON
void export_path(const std::string& dir, const sphere::Grid& g, const geodesic::PathResult& p, std::ostream& out = std::cout) {
  pipeline::write_path(dir, g, p.path);
  out << "wrote " << p.path.size() << " surfaces to " << dir << "/path_*.ply (same colour = corresponding points)\n";
  // surfaces of an earlier, longer export stay beside this one: said, not deleted (not ours to remove)
  int stale = 0;
  for (int k = static_cast<int>(p.path.size());; ++k) {
    const std::string f = pipeline::path_files(dir, k + 1).back();
    if (!std::filesystem::exists(f)) break;
    ++stale;
  }
  if (stale)
    std::cerr << "atlas: note: " << dir << " also holds " << stale << " path_NN.ply files from an earlier, longer export (from path_"
              << (p.path.size() < 10 ? "0" : "") << p.path.size() << ".ply on), which are not of this path\n";
}

int run_geodesic(const GeodesicArgs& a) {
  const CommandClock clock;
  shape_space::DistanceOptions o = distance_options(a);
  if (!a.export_dir.empty()) check_outputs(pipeline::path_files(a.export_dir, a.steps + 1), a.force);
  if (file_extension(a.a) == ".h5") {
    check_pair_mode(true, a.b, a.landmarks, a.grid, a.fixed, a.moving);
    const pipeline::StoredGeodesic s = pipeline::geodesic_in_atlas(a.a, a.fixed, a.moving, o, a.store_path);
    // the atlas part (reading the two shapes, storing the result, its commit): the call less the distance
    const double atlas_io = clock.elapsed() - s.result.seconds;
    if (a.json) {
      print_json(s.result, o.symmetric, s.a, s.b);
      if (!a.export_dir.empty()) export_path(a.export_dir, s.grid, s.result.path, std::cerr);
      return 0;
    }
    print(s.result, o.symmetric);
    std::cout << "stored geodesic " << s.a << " - " << s.b << " in " << a.a << "\n";
    const auto t_out = Clock::now();
    if (!a.export_dir.empty()) export_path(a.export_dir, s.grid, s.result.path);
    std::cout << clock.line(time_parts("atlas read and store", atlas_io, s.result, since(t_out)));
    return 0;
  }
  if (a.b.empty()) throw UsageError("geodesic needs two grid-surface files (or an atlas with --fixed/--moving)");
  check_pair_mode(false, a.b, a.landmarks, a.grid, a.fixed, a.moving);
  if (a.store_path) throw UsageError("--store-path is for an atlas (.h5); with two files, --export DIR writes the path");
  const pipeline::SurfacePair p = pipeline::read_surface_pair(a.a, a.b, a.grid, a.landmarks);
  o.landmarks = p.standard;
  const double input = clock.elapsed();
  const auto r = shape_space::shape_distance(*p.grid, p.a.surface(), p.b.surface(), o);
  if (a.json) {
    print_json(r, o.symmetric, a.a, a.b);
    if (!a.export_dir.empty()) export_path(a.export_dir, *p.grid, r.path, std::cerr);
    return 0;
  }
  print(r, o.symmetric);
  const auto t_out = Clock::now();
  if (!a.export_dir.empty()) export_path(a.export_dir, *p.grid, r.path);
  std::cout << clock.line(time_parts("input", input, r, since(t_out)));
  return 0;
}

}  // namespace

Runner add_geodesic(CLI::App& app) {
  auto args = std::make_shared<GeodesicArgs>();
  auto* sub = app.add_subcommand("geodesic", "Elastic shape distance and geodesic path between two surfaces");
  sub->add_option("a", args->a, "First grid-surface file, or an atlas (.h5)")->required();
  sub->add_option("b", args->b, "Second grid-surface file");
  sub->add_option("--steps", args->steps, "Path steps T (T+1 surfaces)")->default_val(8);
  sub->add_option("--landmarks", args->landmarks, "Landmark files for A and B")->expected(2);
  sub->add_option("--grid", args->grid, "Resample both onto an N_THETA x N_PHI grid")->expected(2)->check(int_range(2, 8192));
  sub->add_flag("--one-way", args->one_way, "Register B onto A only (faster; the distance is then not symmetric)");
  sub->add_option("--fixed", args->fixed, "Atlas mode: id or name of the first shape");
  sub->add_option("--moving", args->moving, "Atlas mode: id or name of the second shape");
  sub->add_flag("--store-path", args->store_path, "Atlas mode: store the T+1 path surfaces too");
  sub->add_option("--export", args->export_dir, "Write the path as T+1 PLY meshes with correspondence colours");
  add_force_option(sub, args->force);
  sub->add_flag("--json", args->json, "The distance and the path's figures as JSON (every digit)");
  return [args] { return run_geodesic(*args); };
}

}  // namespace atlas::app

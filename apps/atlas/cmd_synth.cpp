// atlas synth OUTDIR [--shape creature|sphere|ellipsoid|star] [--count N] [--seed S] ...
// Writes, per shape: NAME.off (mesh), NAME.landmarks.txt (vertex ids), NAME.grid.txt (grid surface).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/synth/shapes.h"
#include "commands.h"

namespace atlas::app {
namespace {

struct SynthArgs {
  std::string out_dir;
  std::string shape = "creature";
  int count = 1;
  std::uint64_t seed = 1;
  int subdivisions = 5;
  int n_theta = sphere::Grid::kDefaultNTheta, n_phi = sphere::Grid::kDefaultNPhi;
  double bend = -1000;  // knee bend override (degrees) for creatures
  double tail = -1000;  // tail bend override (degrees) for creatures
  bool force = false;
};

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

int run_synth(const SynthArgs& a) {
  if (a.shape != "creature" && a.shape != "sphere" && a.shape != "ellipsoid" && a.shape != "star")
    throw UsageError("unknown shape '" + a.shape + "' (creature, sphere, ellipsoid, star)");
  std::vector<std::string> outputs;
  for (int i = 0; i < a.count; ++i)
    for (const char* ext : {".off", ".landmarks.txt", ".grid.txt"})
      outputs.push_back((std::filesystem::path(a.out_dir) / (a.shape + std::to_string(i) + ext)).string());
  check_outputs(outputs, a.force);
  const sphere::Grid grid(a.n_theta, a.n_phi);  // before the folder: a bad grid leaves nothing behind
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec) throw IoError(a.out_dir, "cannot create folder: " + ec.message());
  std::mt19937_64 rng(a.seed);
  for (int i = 0; i < a.count; ++i) {
    synth::SyntheticShape s;
    std::string name;
    if (a.shape == "creature") {
      synth::CreatureOptions o;
      if (a.count > 1 || a.seed != 1) {  // a family: vary lengths, bends and thickness
        o.leg_length = uniform(rng, 0.8, 1.2);
        o.tail_length = uniform(rng, 0.6, 1.1);
        o.neck_length = uniform(rng, 0.35, 0.55);
        for (auto& b : o.leg_bend_deg) b = uniform(rng, -30, 30);
        o.tail_bend_deg = uniform(rng, -20, 50);
        o.thickness = uniform(rng, 0.8, 1.2);
      }
      if (a.bend > -1000) o.leg_bend_deg = {a.bend, a.bend, -a.bend, -a.bend};
      if (a.tail > -1000) o.tail_bend_deg = a.tail;
      s = synth::creature(o);
    } else if (a.shape == "sphere") {
      s = synth::unit_sphere();
    } else if (a.shape == "ellipsoid") {
      s = synth::ellipsoid(1.0, uniform(rng, 0.5, 0.9), uniform(rng, 0.3, 0.6));
    } else if (a.shape == "star") {
      synth::StarOptions o;
      o.seed = a.seed + i;
      s = synth::star_shape(o);
    } else {
      throw UsageError("unknown shape '" + a.shape + "' (creature, sphere, ellipsoid, star)");
    }
    name = a.shape + std::to_string(i);
    const auto base = (std::filesystem::path(a.out_dir) / name).string();
    const synth::SyntheticMesh sm = synth::sample_mesh(s, a.subdivisions);
    mesh::write_mesh(base + ".off", sm.mesh);
    landmarks::LandmarkSet set;
    for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) {
      landmarks::Landmark l;
      l.vertex = sm.landmark_vertices[k];
      l.name = s.landmark_names[k];
      set.items.push_back(l);
    }
    set.mirror_pairs = s.mirror_pairs;  // left/right pairs (creatures): `pair` lines
    landmarks::write_landmarks(base + ".landmarks.txt", set);
    sphere::write_grid_surface(base + ".grid.txt", grid, synth::sample_grid(grid, s), "synthetic " + s.name);
    std::cout << "wrote " << base << ".{off,landmarks.txt,grid.txt} (" << sm.mesh.V.rows() << " vertices, "
              << set.size() << " landmarks)\n";
  }
  return 0;
}

}  // namespace

Runner add_synth(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  auto* sub = app.add_subcommand("synth", "Generate synthetic shapes (mesh, landmarks and grid surface)");
  sub->add_option("out_dir", args->out_dir, "Output folder")->required();
  sub->add_option("--shape", args->shape, "creature, sphere, ellipsoid or star")->default_val("creature");
  sub->add_option("--count", args->count, "How many shapes")->default_val(1)->check(int_range(1, 10000));
  sub->add_option("--seed", args->seed, "Random seed of the family")->default_val(1)->check(seed_value());
  sub->add_option("--subdivisions", args->subdivisions, "Icosphere level of the meshes")
      ->default_val(5)
      ->check(int_range(0, 7));
  add_grid_options(sub, args->n_theta, args->n_phi);
  sub->add_option("--knee-bend", args->bend, "Creatures: knee bend of every leg in degrees")->check(finite_range(-180, 180));
  sub->add_option("--tail-bend", args->tail, "Creatures: tail bend in degrees (positive: tip upward)")->check(finite_range(-180, 180));
  add_force_option(sub, args->force);
  return [args] { return run_synth(*args); };
}

}  // namespace atlas::app

// Log and exp maps: for fixed pairs at the default grid, log_map (registration + the log's tight
// straightening), then exp_map of the shooting vector, and how far exp(log(f)) lands from the
// registered f (relative to the distance); at the default T = 8 and with T = 16 on the last level.
// Usage: shape_space_bench [--t16] [DATA_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/log_map.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/synth/shapes.h"
#include "em_pairs.h"

using namespace atlas;

int main(int argc, char** argv) {
  init_process(argv);
  std::string data = ATLAS_SHARED_DATA;
  bool t16 = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--t16") t16 = true;
    else data = a;
  }
  const auto grid = std::make_shared<const sphere::Grid>();
  const sphere::Grid& g = *grid;
  struct Pair {
    std::string name;
    Points a, b;
    bool reg;
  };
  std::vector<Pair> pairs;
  synth::CreatureOptions bent;
  bent.leg_bend_deg = {60, 15, -15, -15};
  pairs.push_back({"creature knee 15/60", synth::sample_grid(g, synth::creature()), synth::sample_grid(g, synth::creature(bent)), false});
  if (std::filesystem::is_directory(data + "/elasticMetrics_50x99"))
    for (auto [a, b] : {std::pair{"hand4", "hand5"}, {"cat1", "cat2"}, {"horse0", "horse2"}})
      pairs.push_back({std::string(a) + "-" + b, test::load_em(data, ATLAS_SOURCE_DIR, a, g).f,
                       test::load_em(data, ATLAS_SOURCE_DIR, b, g).f, true});
  shape_space::LogOptions lo;
  if (t16) lo.path.levels = {{4, 4, 3, 150}, {8, 8, 3, 150}, {16, 8, 3, 150}, {16, 8, 1, 300}};
  const shape_space::ExpOptions eo = shape_space::ExpOptions::matching(lo.path);
  std::printf("grid %d x %d, T = %d, L = %d; log: registration (unconstrained; none for the creature pair) + straightening\n",
              g.n_theta(), g.n_phi(), eo.steps, eo.degree);
  std::printf("| pair | distance | log s | L-BFGS its | exp status | exp s | shots | Newton | GMRES | exp(log f) error / d |\n");
  std::printf("|---|---:|---:|---:|---|---:|---:|---:|---:|---:|\n");
  for (const Pair& p : pairs) {
    const auto mu = shape_space::PreShape::normalised(grid, p.a), f = shape_space::PreShape::normalised(grid, p.b);
    shape_space::LogOptions o = lo;
    o.register_shapes = p.reg;
    const auto t0 = std::chrono::steady_clock::now();
    const shape_space::LogResult lg = shape_space::log_map(mu, f, o);
    const double log_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const shape_space::ExpResult e = shape_space::exp_map(mu, lg.v, eo);
    const double err = e.f.size() ? sphere::norm(g, qmap::q_map(g, e.f) - qmap::q_map(g, lg.registered)) / lg.distance : 1.0;
    std::printf("| %s | %.5f | %.2f | %d | %s | %.2f | %d | %d | %d | %.1e |\n", p.name.c_str(), lg.distance, log_s,
                lg.path.iterations, shape_space::to_string(e.status), e.seconds, e.shots, e.newton_iterations, e.cg_iterations, err);
    std::fflush(stdout);
  }
  return 0;
}

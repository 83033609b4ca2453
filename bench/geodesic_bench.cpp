// Shape distance benchmark: registration (both directions) + path straightening (T = 8) for fixed
// pairs at the default grid, on 1 and 2 threads. Prints: pair, distance, linear-path length, chord,
// E / length^2, L-BFGS iterations, wall time on 1 and 2 threads (median of 3).
// Usage: geodesic_bench [DATA_DIR]
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "atlas/core/process.h"
#include "atlas/core/threads.h"
#include "atlas/shape_space/shape_distance.h"
#include "em_pairs.h"
#include "planted.h"

using namespace atlas;

int main(int argc, char** argv) {
  atlas::init_process(argv);
  atlas::set_adaptive_threads(false);  // the table compares exactly 1 and 2 threads
  const std::string data = argc > 1 ? argv[1] : ATLAS_SHARED_DATA;
  const sphere::Grid g;
  struct Pair {
    std::string name;
    Points a, b;
  };
  std::vector<Pair> pairs;
  {
    synth::CreatureOptions s, bent;
    bent.leg_bend_deg = {90, 15, -15, -15};
    pairs.push_back({"creature knee 15/90", qmap::normalise(g, synth::sample_grid(g, synth::creature(s))),
                     qmap::normalise(g, synth::sample_grid(g, synth::creature(bent)))});
  }
  if (std::filesystem::is_directory(data + "/elasticMetrics_50x99"))
    for (auto [a, b] : {std::pair{"cat1", "cat2"}, {"horse0", "horse2"}, {"hand4", "hand5"}})
      pairs.push_back({std::string(a) + "-" + b, test::load_em(data, ATLAS_SOURCE_DIR, a, g).f,
                       test::load_em(data, ATLAS_SOURCE_DIR, b, g).f});
  std::printf("grid %d x %d, path T = 8, wall = median of 3 runs\n", g.n_theta(), g.n_phi());
  std::printf("%-20s %9s %9s %9s %8s %6s %8s %8s %8s %6s\n", "pair", "distance", "linear", "chord", "E/l^2", "iters",
              "1 thr s", "reg s", "2 thr s", "2t/1t");
  for (const Pair& p : pairs) {
    shape_space::DistanceResult r;
    double t[3];
    double reg = 0;
    auto time = [&](int threads) {
      omp_set_num_threads(threads);
      for (double& x : t) {
        const auto t0 = std::chrono::steady_clock::now();
        r = shape_space::shape_distance(g, p.a, p.b);
        x = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      }
      std::sort(t, t + 3);
      return t[1];
    };
    const double t1 = time(1);
    reg = t1 - r.path.seconds;
    const double t2 = time(2);
    std::printf("%-20s %9.5f %9.5f %9.5f %8.4f %6d %8.3f %8.3f %8.3f %6.2f\n", p.name.c_str(), r.distance,
                r.path.linear_length, r.path.chord, r.path.speed_ratio(), r.path.iterations, t1, reg, t2, t2 / t1);
  }
  return 0;
}

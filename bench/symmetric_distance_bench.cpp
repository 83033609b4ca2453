// The symmetric shape distance of the landmarked real pairs (issue 20's table): cat1-cat2,
// horse0-horse2, hand4-hand5 from ../shared/data/elasticMetrics_50x99 with the landmark files of
// datasets/landmarks/elasticMetrics, read as `atlas geodesic A B --landmarks LA LB` reads them,
// on the default grid, one thread. Prints the distance and the median (and minimum) of R runs of
// the whole distance and of its parts: both registrations, the direction choice (the two quick
// paths), the final path; then the path's E / l^2 and d(B, A) - d(A, B) (one more, untimed run in
// the other argument order: 0 when the symmetric mode is symmetric). With --jitter J, also the distance's spread under J perturbations of
// the input at round-off level (every coordinate of B times 1 + 1e-13 n, n standard normal, seeds
// 1..J): how far a single distance moves when only its last bits do (docs/geodesics.md), beside
// the spread of the kept registration's energy and chord (where the distance's spread comes from).
// --path-tol T straightens every path to the relative tolerance T instead (iteration caps 2000):
// with T far below the default 2e-4 the spread that remains is the registration's.
// --choice-iterations K sets DistanceOptions::choice_iterations (how many iterations of the last
// path level each direction runs before the shorter is chosen; 0: the coarse levels choose).
// Usage: symmetric_distance_bench [--runs R] [--jitter J] [--path-tol T] [--choice-iterations K] [DATA_DIR]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/core/threads.h"
#include "atlas/pipeline/grid_inputs.h"
#include "atlas/shape_space/shape_distance.h"

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#endif

using namespace atlas;

int main(int argc, char** argv) {
  atlas::init_process(argv);
  atlas::set_adaptive_threads(false);
#ifdef ATLAS_WITH_OPENMP
  omp_set_num_threads(1);
#endif
  std::string data = ATLAS_SHARED_DATA;
  int runs = 5, jitter = 0;
  double path_tol = 0;
  int choice_iterations = shape_space::DistanceOptions{}.choice_iterations;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--jitter" && i + 1 < argc) jitter = std::max(0, std::atoi(argv[++i]));
    else if (a == "--path-tol" && i + 1 < argc) path_tol = std::atof(argv[++i]);
    else if (a == "--choice-iterations" && i + 1 < argc) choice_iterations = std::max(0, std::atoi(argv[++i]));
    else data = a;
  }
  const std::string em = data + "/elasticMetrics_50x99/", lm = std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/elasticMetrics/";
  if (!std::filesystem::is_directory(em)) {
    std::printf("no data at %s\n", em.c_str());
    return 1;
  }
  std::printf("symmetric distance, default grid 72 x 144, one thread, median (min) of %d runs, choice iterations %d\n", runs,
              choice_iterations);
  std::printf("| pair | distance | total s | registrations s | direction choice s | path s | L-BFGS its | E / l^2 | d(B, A) - d(A, B) |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<std::string> spread;
  for (auto [a, b] : {std::pair{"cat1", "cat2"}, {"horse0", "horse2"}, {"hand4", "hand5"}}) {
    const auto p = pipeline::read_surface_pair(em + a + "_50_99.txt", em + b + "_50_99.txt", {},
                                               {lm + a + ".txt", lm + b + ".txt"});
    shape_space::DistanceOptions o;
    o.landmarks = p.standard;
    o.choice_iterations = choice_iterations;
    if (path_tol > 0) {
      o.path.rel_tol = path_tol;
      for (auto& level : o.path.levels) level.max_iterations = 2000;
    }
    std::vector<double> total, reg, choice, path;
    shape_space::DistanceResult r;
    for (int k = 0; k < runs; ++k) {
      r = shape_space::shape_distance(*p.grid, p.a.surface(), p.b.surface(), o);
      total.push_back(r.seconds);
      reg.push_back(r.registration_seconds);
      choice.push_back(r.choice_seconds);
      path.push_back(r.path.seconds);
    }
    auto med = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    auto mn = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
    // the other argument order, once (not timed): the symmetric distance must be the same number
    const double back = shape_space::shape_distance(*p.grid, p.b.surface(), p.a.surface(), o).distance;
    std::printf("| %s-%s | %.10f | %.3f (%.3f) | %.3f | %.3f | %.3f | %d | %.6f | %.3g |\n", a, b, r.distance, med(total), mn(total),
                med(reg), med(choice), med(path), r.path.iterations, r.path.speed_ratio(), back - r.distance);
    std::fflush(stdout);
    if (jitter > 0) {
      std::vector<double> d, energy, chord;
      for (int seed = 1; seed <= jitter; ++seed) {
        Points f2 = p.b.surface();
        std::mt19937_64 gen(seed);
        std::normal_distribution<double> n(0.0, 1.0);
        for (Eigen::Index i = 0; i < f2.rows(); ++i)
          for (int c = 0; c < 3; ++c) f2(i, c) *= 1.0 + 1e-13 * n(gen);
        const shape_space::DistanceResult rj = shape_space::shape_distance(*p.grid, p.a.surface(), f2, o);
        d.push_back(rj.distance / r.distance - 1.0);
        energy.push_back(rj.registration.final_energy / r.registration.final_energy - 1.0);
        chord.push_back(rj.path.chord / r.path.chord - 1.0);
      }
      const int beyond = int(std::count_if(d.begin(), d.end(), [](double x) { return std::abs(x) > 0.005; }));
      std::sort(d.begin(), d.end());
      const auto [e_lo, e_hi] = std::minmax_element(energy.begin(), energy.end());
      const auto [c_lo, c_hi] = std::minmax_element(chord.begin(), chord.end());
      char line[320];
      std::snprintf(line, sizeof line, "| %s-%s | %d | %+.2f%% | %+.2f%% | %+.2f%% | %d of %d | %+.2f..%+.2f%% | %+.2f..%+.2f%% |", a, b,
                    jitter, 100 * d.front(), 100 * d[d.size() / 2], 100 * d.back(), beyond, jitter, 100 * *e_lo, 100 * *e_hi,
                    100 * *c_lo, 100 * *c_hi);
      spread.push_back(line);
    }
  }
  if (!spread.empty()) {
    std::printf("\ndistance under round-off perturbations of B (1e-13 relative), relative to the unperturbed one\n");
    std::printf("| pair | runs | min | median | max | beyond 0.5%% | registration E | chord |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const auto& l : spread) std::printf("%s\n", l.c_str());
  }
  return 0;
}

// How well the symmetric distance chooses its direction: for every pair of an atlas's shapes
// (default: the atlas distance_bench builds, out/distance_bench/shapes.h5) both registrations,
// both directions' paths finished (the truth: which direction is shorter), the lengths the choice
// can be made on (after the coarse levels; after 2, 4, 8 iterations of the last level), and the
// distance the library returns with choice_iterations 0 and with its default. Prints, per rule,
// how often it keeps the longer direction and by how much the distance then exceeds the shorter
// path (worst, and the mean over all pairs), and the choice's share of the time.
// Pairs run in parallel (one per thread). Usage: direction_choice_bench [ATLAS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "atlas/core/process.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/shape_space/shape_distance.h"

using namespace atlas;

namespace {
constexpr int kProbes = 3;
constexpr int kProbe[kProbes] = {2, 4, 8};
struct PairLengths {
  int i = 0, j = 0;
  double quick[2] = {0, 0}, probe[kProbes][2] = {}, finished[2] = {0, 0};  // [0]: b onto a, [1]: a onto b
  shape_space::DistanceResult coarse, library;  // choice_iterations 0 and the default
};
}  // namespace

int main(int argc, char** argv) {
  atlas::init_process(argv);
  const std::string atlas = argc > 1 ? argv[1] : "out/distance_bench/shapes.h5";
  if (!std::filesystem::exists(atlas)) {
    std::fprintf(stderr, "direction_choice_bench: no atlas %s (run distance_bench first, or name one)\n", atlas.c_str());
    return 1;
  }
  const pipeline::DistanceJob job = pipeline::prepare_distance_job(atlas, pipeline::shapes_of_class(io::AtlasReader(atlas), ""));
  const int n = static_cast<int>(job.shapes.size());
  std::vector<PairLengths> rows;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) rows.push_back({i, j});
  const auto& o = job.options;
  shape_space::DistanceOptions coarse = o;
  coarse.choice_iterations = 0;
  const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(dynamic, 1)
  for (int t = 0; t < static_cast<int>(rows.size()); ++t) {
    PairLengths& p = rows[static_cast<size_t>(t)];
    const Points& a = job.shapes[static_cast<size_t>(p.i)].surface();
    const Points& b = job.shapes[static_cast<size_t>(p.j)].surface();
    const auto& g = job.shapes[static_cast<size_t>(p.i)].grid();
    const auto forward = shape_space::register_for_distance(g, a, b, o);
    const auto backward = shape_space::register_for_distance(g, b, a, o);
    const Points* fixed[2] = {&a, &b};
    const Points* moved[2] = {&forward.registered, &backward.registered};
    for (int d = 0; d < 2; ++d) {
      const auto part = geodesic::straighten_partial(g, *fixed[d], *moved[d], o.path);
      p.quick[d] = part.length;
      for (int m = 0; m < kProbes; ++m)
        p.probe[m][d] = geodesic::advance_partial(g, *fixed[d], *moved[d], o.path, part, kProbe[m]).length;
      p.finished[d] = geodesic::straighten_from(g, *fixed[d], *moved[d], o.path, part).length;
    }
    p.coarse = shape_space::finish_distance(g, a, b, forward, backward, coarse);
    p.library = shape_space::finish_distance(g, a, b, forward, backward, o);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d shapes, %zu pairs, %.1f s; library default choice_iterations %d\n", n, rows.size(), s, o.choice_iterations);
  std::printf("| choosing on | pairs that keep the longer path | worst excess | mean excess over all pairs |\n|---|---:|---:|---:|\n");
  // a rule picks direction 1 when its length there is shorter; its excess is the kept finished
  // path over the shorter one
  auto row = [&](const char* what, auto pick_reverse) {
    int wrong = 0;
    double worst = 0, sum = 0;
    for (const auto& p : rows) {
      const double kept = p.finished[pick_reverse(p) ? 1 : 0], shorter = std::min(p.finished[0], p.finished[1]);
      const double excess = kept / shorter - 1;
      if (kept > shorter) ++wrong;
      worst = std::max(worst, excess);
      sum += excess;
    }
    std::printf("| %s | %d | %.2f%% | %.3f%% |\n", what, wrong, 100 * worst, 100 * sum / rows.size());
  };
  row("the coarse levels", [](const PairLengths& p) { return p.quick[1] < p.quick[0]; });
  for (int m = 0; m < kProbes; ++m) {
    const std::string what = "+ " + std::to_string(kProbe[m]) + " iterations of the last level";
    row(what.c_str(), [m](const PairLengths& p) { return p.probe[m][1] < p.probe[m][0]; });
  }
  // what the library returns (its finished path restarts after the choice's iterations, so its
  // distance differs from the uninterrupted finished path by the tolerance)
  for (int k = 0; k < 2; ++k) {
    int wrong = 0;
    double worst = 0, sum = 0, choice = 0, total = 0;
    for (const auto& p : rows) {
      const auto& r = k ? p.library : p.coarse;
      const double shorter = std::min(p.finished[0], p.finished[1]);
      if (r.flipped != (p.finished[1] < p.finished[0])) ++wrong;
      worst = std::max(worst, r.distance / shorter - 1);
      sum += r.distance / shorter - 1;
      choice += r.choice_seconds;
      total += r.choice_seconds + r.path.seconds;
    }
    std::printf("| library, choice_iterations %d | %d | %.2f%% | %.3f%% |  (choice %.0f%% of the paths' time)\n",
                k ? o.choice_iterations : 0, wrong, 100 * worst, 100 * sum / rows.size(), 100 * choice / total);
  }
  // by the coarse levels' gap: where the coarse choice goes wrong
  std::printf("\n| coarse gap below | pairs | keep the longer on the coarse levels | worst excess |\n|---:|---:|---:|---:|\n");
  double lo = 0;
  for (double hi : {0.01, 0.02, 0.05, 0.1, 1e300}) {
    int count = 0, wrong = 0;
    double worst = 0;
    for (const auto& p : rows) {
      const double gap = std::abs(p.quick[0] - p.quick[1]) / std::min(p.quick[0], p.quick[1]);
      if (gap < lo || gap >= hi) continue;
      ++count;
      const double kept = p.finished[p.quick[1] < p.quick[0] ? 1 : 0], shorter = std::min(p.finished[0], p.finished[1]);
      if (kept > shorter) ++wrong;
      worst = std::max(worst, kept / shorter - 1);
    }
    std::printf("| %g | %d | %d | %.2f%% |\n", hi, count, wrong, 100 * worst);
    lo = hi;
  }
  return 0;
}

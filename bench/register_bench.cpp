// Registration benchmark: fixed pairs at the default grid (72 x 144), degrees 3 -> 6 -> 10,
// on 1 and 2 threads. Prints a table: pair, mode, steps, E before / after, wall time (median of
// 3 runs), time per step, 2-thread/1-thread ratio, and whether both thread counts agree bitwise.
// Usage: register_bench [DATA_DIR]   (default ../shared/data; the real pairs are skipped without it)
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/core/threads.h"
#include "em_pairs.h"
#include "planted.h"

using namespace atlas;

namespace {
struct Row {
  std::string pair, mode;
  registration::RegistrationResult r1, r2;
  double before = 0, t1 = 0, t2 = 0;
};

double median3(const std::function<double()>& run) {
  std::vector<double> t;
  for (int i = 0; i < 3; ++i) t.push_back(run());
  std::sort(t.begin(), t.end());
  return t[1];
}
}  // namespace

int main(int argc, char** argv) {
  atlas::init_process(argv);
  atlas::set_adaptive_threads(false);  // the table compares exactly 1 and 2 threads
  const std::string data = argc > 1 ? argv[1] : ATLAS_SHARED_DATA;
  const sphere::Grid g;
  std::vector<Row> rows;
  auto bench = [&](const std::string& pair, const std::string& mode,
                   const std::function<registration::RegistrationResult()>& run, double before) {
    Row row{pair, mode};
    row.before = before;
    omp_set_num_threads(1);
    row.t1 = median3([&] {
      row.r1 = run();
      return row.r1.seconds;
    });
    omp_set_num_threads(2);
    row.t2 = median3([&] {
      row.r2 = run();
      return row.r2.seconds;
    });
    rows.push_back(row);
  };
  {
    const test::Planted P = test::make_planted(g, 0.5, 11);
    const sphere::GridSurfaceSource src(g, P.f2);
    bench("creature planted", "landmarks", [&] { return registration::register_surfaces(g, P.f1, src, P.landmarks); },
          test::energy_before(g, P.f1, P.f2));
  }
  if (std::filesystem::is_directory(data + "/elasticMetrics_50x99")) {
    for (auto [a, b] : {std::pair{"cat1", "cat2"}, {"horse0", "horse2"}, {"hand4", "hand5"}}) {
      const auto A = test::load_em(data, ATLAS_SOURCE_DIR, a, g), B = test::load_em(data, ATLAS_SOURCE_DIR, b, g);
      const std::string pair = std::string(a) + "-" + b;
      bench(pair, "unconstrained", [&] { return test::register_unconstrained(g, A, B).result; },
            test::energy_before(g, A.f, B.f));
      bench(pair, "landmarks", [&] { return test::register_landmarks(g, A, B).result; }, test::energy_before(g, A.f, B.f));
    }
  } else {
    std::printf("(elasticMetrics pairs skipped: %s/elasticMetrics_50x99 not found)\n", data.c_str());
  }
  std::printf("grid %d x %d, degrees 3 -> 6 -> 10, wall = median of 3 runs\n", g.n_theta(), g.n_phi());
  std::printf("%-17s %-13s %6s %10s %10s %7s %9s %9s %9s %7s %8s\n", "pair", "mode", "steps", "E before", "E after",
              "after/b", "1 thr s", "ms/step", "2 thr s", "2t/1t", "bitwise");
  for (const Row& r : rows) {
    const bool same = (r.r1.gamma.array() == r.r2.gamma.array()).all() && r.r1.final_energy == r.r2.final_energy;
    std::printf("%-17s %-13s %6d %10.3e %10.3e %7.3f %9.3f %9.2f %9.3f %7.2f %8s\n", r.pair.c_str(), r.mode.c_str(),
                r.r1.iterations, r.before, r.r1.final_energy, r.r1.final_energy / r.before, r.t1,
                1e3 * r.t1 / std::max(1, r.r1.iterations), r.t2, r.t2 / r.t1, same ? "yes" : "NO");
  }
  return 0;
}

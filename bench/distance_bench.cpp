// Distance matrix benchmark: every pair of S shapes (default 20: TOSCA cats, dogs and horses with
// their class landmarks, or synthetic creatures without the data) at the default grid through
// pipeline::distances_in_atlas, on 1 and on 2 threads (pairs in parallel, one per thread). Prints
// the wall time, the time per pair, the 2-thread speed-up, and the projected time for 100 and 1000
// shapes (pairs grow as S (S - 1) / 2), and the mean distance over the pairs. Usage:
// distance_bench [--shapes S] [--pairs-only] [--matrix FILE] [--choice-iterations K] [DATA_DIR];
// --pairs-only runs only the default mode (2 threads, pairs in parallel), --matrix writes the
// matrix (ids on the first line), --choice-iterations sets DistanceOptions::choice_iterations.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "atlas/core/process.h"
#include "atlas/core/threads.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/synth/shapes.h"

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#endif

using namespace atlas;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  atlas::init_process(argv);
  atlas::set_adaptive_threads(false);  // exactly 1 and 2 threads
  std::string data = ATLAS_SHARED_DATA;
  int S = 20;
  std::string matrix_file;  // --matrix FILE: the matrix (ids in the first line), for comparing versions
  bool pairs_only = false;  // --pairs-only: only the default mode (2 threads, pairs in parallel)
  shape_space::DistanceOptions opts;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--shapes" && i + 1 < argc) S = std::atoi(argv[++i]);
    else if (a == "--matrix" && i + 1 < argc) matrix_file = argv[++i];
    else if (a == "--pairs-only") pairs_only = true;
    else if (a == "--choice-iterations" && i + 1 < argc) opts.choice_iterations = std::max(0, std::atoi(argv[++i]));
    else data = a;
  }
  const std::string out = "out/distance_bench";
  fs::create_directories(out);
  const std::string atlas = out + "/shapes.h5";
  io::AtlasWriter::create(atlas, sphere::Grid(), true);
  std::vector<pipeline::AddItem> items;
  const std::string tosca = data + "/tosca_hires";
  std::string what;
  if (fs::is_directory(tosca)) {
    what = "TOSCA cats, dogs and horses";
    for (int k = 0; k < 40 && static_cast<int>(items.size()) < S; ++k)
      for (const char* cls : {"cat", "dog", "horse"}) {
        const std::string f = tosca + "/" + cls + std::to_string(k) + ".off";
        if (fs::exists(f) && static_cast<int>(items.size()) < S)
          items.push_back({f, std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/tosca/" + cls + ".txt", cls, ""});
      }
  } else {
    what = "synthetic creatures";
    for (int k = 0; k < S; ++k) {
      synth::CreatureOptions o;
      o.leg_bend_deg = {-30.0 + 3 * k, 15, -15, 10.0 - 2 * k};
      const auto shape = synth::creature(o);
      const auto sm = synth::sample_mesh(shape, 4);
      const std::string base = out + "/creature" + std::to_string(k);
      mesh::write_mesh(base + ".off", sm.mesh);
      std::FILE* lm = std::fopen((base + ".txt").c_str(), "w");
      for (size_t i = 0; i < sm.landmark_vertices.size(); ++i)
        std::fprintf(lm, "%d # %s\n", sm.landmark_vertices[i], shape.landmark_names[i].c_str());
      std::fclose(lm);
      items.push_back({base + ".off", base + ".txt", "creature", ""});
    }
  }
  pipeline::add_shapes(atlas, items);
  const auto ids = pipeline::shapes_of_class(io::AtlasReader(atlas), "");
  const int n = static_cast<int>(ids.size());
  const int pairs = n * (n - 1) / 2;
  std::printf("distance matrix of %d %s (%d pairs), default grid 72 x 144, symmetric distance (choice iterations %d)\n", n,
              what.c_str(), pairs, opts.choice_iterations);
  std::printf("| threads | parallel over | wall s | s per pair | speed-up |\n|---:|---|---:|---:|---:|\n");
  double t1 = 0;
  Eigen::MatrixXd first;
  for (auto [threads, pairs_parallel] : {std::pair{1, false}, {2, false}, {2, true}}) {
    if (pairs_only && !(threads == 2 && pairs_parallel)) continue;
    {  // start from an empty matrix
      io::AtlasWriter w(atlas);
      w.put_distances(io::DistanceMatrix{});
      w.commit();
    }
#ifdef ATLAS_WITH_OPENMP
    omp_set_num_threads(threads);
#endif
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = pipeline::distances_in_atlas(atlas, ids, opts, 1000000, {}, pairs_parallel);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (first.size() == 0) {
      t1 = s;
      first = r.matrix.d;
      double sum = 0;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) sum += first(i, j);
      std::printf("(mean distance over the %d pairs %.6f)\n", pairs, sum / pairs);
      if (!matrix_file.empty()) {
        std::FILE* f = std::fopen(matrix_file.c_str(), "w");
        if (!f) {
          std::fprintf(stderr, "distance_bench: cannot write the matrix to %s\n", matrix_file.c_str());
          return 1;
        }
        for (const auto& id : ids) std::fprintf(f, "%s ", id.c_str());
        std::fprintf(f, "\n");
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j) std::fprintf(f, "%.17g ", first(i, j));
          std::fprintf(f, "\n");
        }
        if (std::fclose(f) != 0) {
          std::fprintf(stderr, "distance_bench: writing the matrix to %s failed\n", matrix_file.c_str());
          return 1;
        }
      }
    }
    std::printf("| %d | %s | %.1f | %.3f | %.2f |%s\n", threads, pairs_parallel ? "pairs" : "each pair's loops", s, s / pairs,
                t1 / s, threads == 2 && !pairs_only ? ((r.matrix.d.array() == first.array()).all() ? "  (bitwise the same matrix)" : "  (MATRIX DIFFERS)") : "");
    if (threads == 2 && pairs_parallel) {  // the default mode
      const double per_pair = s / pairs;
      for (int m : {100, 1000})
        std::printf("projected for %d shapes on 2 threads: %d pairs, %.1f hours\n", m, m * (m - 1) / 2,
                    per_pair * m * (m - 1) / 2 / 3600);
    }
    std::fflush(stdout);
  }
  return 0;
}

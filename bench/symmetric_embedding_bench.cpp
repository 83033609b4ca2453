// The mirror-symmetric embedding of stored meshes (param/symmetric_embedding.h; docs/statistics.md,
// "Symmetric embedding"): for every parameterised shape of an atlas (or the shapes named), its mesh
// on the stored embedding is made mirror-symmetric with the atlas's standard landmarks and pairs,
// on one thread, RUNS times (the minimum time is printed, and every run must give the first one's
// embedding bit for bit). Prints the mirror gap, the mean chord to the mirror before and after, the
// pull's sweeps and the chord after it, the steps, the untangling's iterations and the time, and the totals.
// Usage: symmetric_embedding_bench ATLAS [ID|NAME ...] [--runs R] [--pull S] [--weight W]
//   (R default 3; S, W: SymmetrizeOptions::pull_sweeps and pull_weight, default the library's; S 0: steps only)
// Try: the 12 TOSCA poses of docs/statistics.md (atlas add of cat1 cat2 cat7 cat8 cat10 dog1 dog2
// dog5 horse5 horse6 horse10 horse14 with their class landmarks).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/param/symmetric_embedding.h"
#include "atlas/pipeline/atlas_workflow.h"

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#endif

using namespace atlas;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: symmetric_embedding_bench ATLAS [ID|NAME ...] [--runs R]\n");
    return 2;
  }
#ifdef ATLAS_WITH_OPENMP
  omp_set_num_threads(1);
#endif
  try {
    const std::string atlas = argv[1];
    int runs = 3;
    param::SymmetrizeOptions so;
    std::vector<std::string> wanted;
    for (int a = 2; a < argc; ++a) {
      const std::string s = argv[a];
      if (s == "--runs" && a + 1 < argc) runs = std::max(1, std::atoi(argv[++a]));
      else if (s == "--pull" && a + 1 < argc) so.pull_sweeps = std::max(0, std::atoi(argv[++a]));
      else if (s == "--weight" && a + 1 < argc) so.pull_weight = std::atof(argv[++a]);
      else wanted.push_back(s);
    }
    const io::AtlasReader r(atlas);
    const auto st = r.standard_landmarks();
    if (!st || st->mirror_pairs.empty()) {
      std::fprintf(stderr, "%s: the atlas's landmarks have no left/right pairs\n", atlas.c_str());
      return 1;
    }
    std::vector<std::string> ids;
    if (wanted.empty()) {
      for (const auto& id : r.shape_ids())
        if (r.shape(id).embedding) ids.push_back(id);
    } else {
      for (const auto& w : wanted) ids.push_back(pipeline::resolve_shape(r, w));
    }
    std::printf("%-9s %-12s %7s %8s %8s %6s %8s %8s %6s %9s %9s %s\n", "id", "name", "V", "gap", "chord", "pull", "pulled",
                "after", "steps", "untangle", "min s", "same bits");
    double total = 0;
    int all_same = 1;
    for (const auto& id : ids) {
      const io::ShapeRecord rec = r.shape(id);
      if (!rec.embedding || rec.landmark_vertices.empty()) continue;
      double best = std::numeric_limits<double>::infinity();
      param::SymmetrizeResult first;
      bool same = true;
      for (int k = 0; k < runs; ++k) {
        param::SymmetrizeResult s =
            param::symmetrise_embedding(rec.mesh, *rec.embedding, rec.landmark_vertices, st->mirror_pairs, st->positions, so);
        best = std::min(best, s.seconds);
        if (k == 0) first = std::move(s);
        else same = same && (s.embedding.array() == first.embedding.array()).all();
      }
      total += best;
      all_same &= same ? 1 : 0;
      std::printf("%-9s %-12s %7lld %8.4f %8.4f %6d %8.4f %8.4f %6d %9d %9.2f %s\n", id.c_str(), rec.name.c_str(),
                  static_cast<long long>(rec.mesh.V.rows()), first.mirror_gap, first.asymmetry_before, first.pull_sweeps,
                  first.asymmetry_pulled, first.asymmetry_after,
                  first.steps, first.untangle_iterations, best, runs > 1 ? (same ? "yes" : "NO") : "-");
    }
    std::printf("total (minimum per shape, one thread): %.1f s for %zu shapes\n", total, ids.size());
    return all_same ? 0 : 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "symmetric_embedding_bench: %s\n", e.what());
    return 1;
  }
}

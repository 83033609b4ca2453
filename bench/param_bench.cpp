// Spherical parameterisation benchmark: every mesh from file to resampled grid surface on one
// thread (read, check, safe repair, embedding, resampling at the default grid), then the quality
// report. Prints a Markdown table (the acceptance table of docs/parameterisation.md).
// Usage: param_bench [--theta T] MESH...   (default: every closed or repairable mesh of the
//        shared data: ../shared/data or ATLAS_DATA_DIR)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/param/parameterise_shape.h"

using namespace atlas;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  atlas::init_process(argv);
  param::ParamOptions o;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--theta" && i + 1 < argc) o.embed.area_weight = std::atof(argv[++i]);
    else files.push_back(a);
  }
  if (files.empty()) {
    const char* env = std::getenv("ATLAS_DATA_DIR");
    const std::string data = env ? env : ATLAS_SHARED_DATA;
    if (!fs::is_directory(data)) {
      std::fprintf(stderr, "param_bench: no meshes given and no shared data found\n");
      return 1;
    }
    for (const char* sub : {"elasticMetrics_50x99", "cgal_genus0", "npm_bunny", "shrec07_laga_sample", "misc_smgtkn", "tosca_hires"})
      for (const auto& e : fs::directory_iterator(data + "/" + sub))
        if (e.path().extension() == ".off") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
  }
  const sphere::Grid grid;
  std::printf("| mesh | V | time s | flips | mean abs log | p5 | p50 | p95 | fidelity mean %% | fidelity p95 %% |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& f : files) {
    const std::string name = fs::path(f).parent_path().filename().string() + "/" + fs::path(f).filename().string();
    try {
      const auto t0 = std::chrono::steady_clock::now();
      mesh::TriMesh m = mesh::read_mesh(f);
      const auto rep = mesh::check_mesh(m);
      if (rep.verdict == mesh::Verdict::NotUsable) {
        std::printf("| %s | %d | refused: %s |||||||\n", name.c_str(), rep.vertices, rep.reason.c_str());
        continue;
      }
      if (rep.verdict == mesh::Verdict::Repairable) m = mesh::repair_mesh(m).mesh;
      param::ParamOptions q = o;
      q.fidelity = false;
      auto r = param::parameterise_shape(m, {}, std::nullopt, grid, q);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const param::SphericalMesh sm(m, r.embedding);
      const auto fi = param::resampling_fidelity(sm, grid);
      std::printf("| %s%s | %d | %.2f | %d | %.3f | %.2f | %.2f | %.2f | %.3f | %.3f |\n", name.c_str(),
                  rep.verdict == mesh::Verdict::Repairable ? " (repaired)" : "", static_cast<int>(m.V.rows()), secs,
                  r.distortion.flipped, r.distortion.mean_abs_log, r.distortion.p5, r.distortion.p50, r.distortion.p95,
                  100 * fi.mean, 100 * fi.p95);
    } catch (const std::exception& e) {
      std::printf("| %s | error: %s |||||||||\n", name.c_str(), e.what());
    }
    std::fflush(stdout);
  }
}

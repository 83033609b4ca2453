// Landmark placement stress benchmark: every mesh of a folder (default: the shared data's
// cgal_genus0) gets N far-apart landmarks (farthest-point sampling of its vertices, the first at the
// vertex of largest x; tests/support/far_landmarks.h) and is parameterised with them sent to the
// first mesh's layout, as `atlas add` does for a collection whose landmarks do not correspond: the
// hardest case for landmark placement. One thread. Prints a Markdown table (docs/parameterisation.md):
// flips, area distortion, landmark error and move, which path placed the landmarks (staged warp,
// the checked diffeomorphic flow, or the flow on a level of the embedding then untangling), time; a
// mesh that fails is a row saying why.
// Usage: landmark_bench [--landmarks N (6)] [--theta T] [--no-flow | --force-flow | --force-untangle] [--flow-level V]
//        [DIR or MESH...]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/param/parameterise_shape.h"
#include "far_landmarks.h"

using namespace atlas;
namespace fs = std::filesystem;

// which path placed the landmarks
static std::string path_of(const param::EmbedStats& st) {
  if (st.untangle_path)
    return "flow + untangling (" + std::to_string(st.untangled_faces) + " faces, " +
           std::to_string(st.untangle_iterations) + " iterations)";
  if (st.flow_legs > 0) return "flow, " + std::to_string(st.flow_legs) + " legs";
  return "staged warp";
}

int main(int argc, char** argv) {
  atlas::init_process(argv);
  param::ParamOptions o;
  o.fidelity = false;
  int n = 6;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--theta" && i + 1 < argc) o.embed.area_weight = std::atof(argv[++i]);
    else if (a == "--landmarks" && i + 1 < argc) n = std::atoi(argv[++i]);
    else if (a == "--no-flow") o.landmark_flow = false;  // the staged warp only (the behaviour before)
    else if (a == "--force-flow") o.embed.force_flow = true;  // the flow only
    else if (a == "--force-untangle") o.embed.force_untangle = true;  // the flow on a level of the embedding, then untangling
    else if (a == "--flow-level" && i + 1 < argc) o.embed.flow_level = std::atoi(argv[++i]);
    else if (fs::is_directory(a)) {
      for (const auto& e : fs::directory_iterator(a))
        if (e.path().extension() == ".off") files.push_back(e.path().string());
    } else files.push_back(a);
  }
  if (files.empty()) {
    const char* env = std::getenv("ATLAS_DATA_DIR");
    const std::string dir = std::string(env ? env : ATLAS_SHARED_DATA) + "/cgal_genus0";
    if (!fs::is_directory(dir)) {
      std::fprintf(stderr, "landmark_bench: no meshes given and %s not found\n", dir.c_str());
      return 1;
    }
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".off") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  const sphere::Grid grid;
  std::optional<Points> targets;
  std::printf("| mesh | V | result | flips | mean abs log | p5 | p95 | landmark error | largest move | path | time s |\n");
  std::printf("|---|---:|---|---:|---:|---:|---:|---:|---:|---|---:|\n");
  int failed = 0;
  for (const auto& f : files) {
    const std::string name = fs::path(f).filename().string();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      mesh::TriMesh m = mesh::read_mesh(f);
      const auto rep = mesh::check_mesh(m);
      if (rep.verdict == mesh::Verdict::NotUsable) throw std::runtime_error("refused: " + rep.reason);
      if (rep.verdict == mesh::Verdict::Repairable) m = mesh::repair_mesh(m).mesh;
      const std::vector<int> lm = test::farthest_point_landmarks(m, n);
      // the first mesh sets the layout by the default path (as in a collection); --force-* apply
      // to the meshes sent onto it
      param::ParamOptions po = o;
      if (!targets) po.embed.force_flow = po.embed.force_untangle = false;
      const auto r = param::parameterise_shape(m, lm, targets, grid, po);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!targets) targets = r.targets;
      std::printf("| %s | %d | ok | %d | %.3f | %.2f | %.2f | %.1e | %.2f | %s | %.2f |\n", name.c_str(),
                  static_cast<int>(m.V.rows()), r.distortion.flipped, r.distortion.mean_abs_log, r.distortion.p5,
                  r.distortion.p95, r.landmark_error, r.max_landmark_move,
                  path_of(r.embed_stats).c_str(),
                  secs);
    } catch (const std::exception& e) {
      ++failed;
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("| %s | | failed: %s |||||||| %.2f |\n", name.c_str(), e.what(), secs);
    }
    std::fflush(stdout);
  }
  std::printf("\n%d of %zu meshes failed\n", failed, files.size());
  return failed ? 2 : 0;
}

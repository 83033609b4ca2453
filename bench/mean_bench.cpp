// Karcher mean and tangent PCA of a class of real shapes (TOSCA cats and horses, 8 poses each,
// with the class landmarks of datasets/landmarks/tosca/) at the default grid: the time per
// iteration and in all, the convergence (F, gradient, status), each member's distance to the mean
// against its average distance to the other members, and the explained variance of the first
// modes. Writes the mean and the first two modes (t = -2, 0, 2) as PLY files to
// out/mean_bench/CLASS/. Usage: mean_bench [--classes cat,horse] [--count 8] [DATA_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "atlas/core/process.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/grid_export.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/shape_space/shape_distance.h"
#include "render.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  atlas::init_process(argv);
  std::string data = ATLAS_SHARED_DATA, classes = "cat,horse";
  int count = 8;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--classes" && i + 1 < argc) classes = argv[++i];
    else if (a == "--count" && i + 1 < argc) count = std::atoi(argv[++i]);
    else data = a;
  }
  const std::string tosca = data + "/tosca_hires";
  if (!fs::is_directory(tosca)) {
    std::printf("mean_bench: %s not found; nothing to do\n", tosca.c_str());
    return 0;
  }
  std::stringstream cs(classes);
  for (std::string cls; std::getline(cs, cls, ',');) {
    // the poses present, in numeric order
    std::vector<int> poses;
    for (int k = 0; k < 40 && static_cast<int>(poses.size()) < count; ++k)
      if (fs::exists(tosca + "/" + cls + std::to_string(k) + ".off")) poses.push_back(k);
    const std::string out = "out/mean_bench/" + cls;
    fs::create_directories(out);
    const std::string atlas = out + "/" + cls + ".h5";
    io::AtlasWriter::create(atlas, sphere::Grid(), true);
    std::vector<pipeline::AddItem> items;
    for (int k : poses)
      items.push_back({tosca + "/" + cls + std::to_string(k) + ".off",
                       std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/tosca/" + cls + ".txt", cls, ""});
    auto t0 = std::chrono::steady_clock::now();
    const auto added = pipeline::add_shapes(atlas, items);
    std::printf("== %s: %d shapes added and parameterised in %.1f s (%d failed)\n", cls.c_str(), added.added, since(t0),
                added.failed);
    t0 = std::chrono::steady_clock::now();
    const auto mean = pipeline::mean_in_atlas(atlas, pipeline::shapes_of_class(io::AtlasReader(atlas), cls), "mean");
    const auto& r = mean.result;
    std::printf("Karcher mean: %s after %zu steps, %.1f s in all (start %s)\n", stats::to_string(r.status), r.trace.size() - 1,
                since(t0), mean.ids[static_cast<size_t>(r.start)].c_str());
    std::printf("| iterate | F | gradient | gradient / spread | step | rejected | exp | s |\n|---:|---:|---:|---:|---:|---:|---|---:|\n");
    for (size_t i = 0; i < r.trace.size(); ++i) {
      const auto& it = r.trace[i];
      std::printf("| %zu | %.5f | %.5f | %.3f | %.2f | %d | %s %.1f s | %.1f |\n", i, it.sum_squares, it.gradient_norm,
                  it.gradient_norm / it.spread, it.step, it.rejected, i == 0 ? "-" : (it.exp_converged ? "converged" : "linear"),
                  it.exp_seconds, it.seconds);
      std::fflush(stdout);
    }
    // each member's distance to the mean against its mean distance to the other members
    std::vector<shape_space::PreShape> shapes;
    {
      const io::AtlasReader a(atlas);
      auto grid = std::make_shared<const sphere::Grid>(a.grid());
      for (const auto& id : mean.ids) shapes.push_back(pipeline::load_pre_shape(a, id, grid));
    }
    const size_t n = shapes.size();
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    t0 = std::chrono::steady_clock::now();
    shape_space::DistanceOptions dopt;
    dopt.landmarks = shapes.front().landmarks();
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j)
        D(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = D(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) =
            shape_space::shape_distance(shapes[i].grid(), shapes[i].surface(), shapes[j].surface(), dopt).distance;
    std::printf("pairwise distances: %zu pairs in %.1f s\n", n * (n - 1) / 2, since(t0));
    std::printf("| shape | d(mean, shape) | mean d(shape, others) | closer to the mean |\n|---|---:|---:|---|\n");
    int closer = 0;
    for (size_t i = 0; i < n; ++i) {
      const double to_mean = r.logs[i].distance, to_others = D.row(static_cast<Eigen::Index>(i)).sum() / (n - 1.0);
      closer += to_mean < to_others;
      std::printf("| %s | %.4f | %.4f | %s |\n", mean.ids[i].c_str(), to_mean, to_others, to_mean < to_others ? "yes" : "no");
    }
    std::printf("closer to the mean than to the others on average: %d of %zu\n", closer, n);
    t0 = std::chrono::steady_clock::now();
    const auto pca = pipeline::pca_in_atlas(atlas, "mean");
    const Eigen::VectorXd ex = pca.pca.explained();
    std::printf("tangent PCA (%.2f s): explained variance of modes 1-3: %.3f %.3f %.3f (cumulative %.3f)\n", since(t0),
                ex.size() > 0 ? ex[0] : 0.0, ex.size() > 1 ? ex[1] : 0.0, ex.size() > 2 ? ex[2] : 0.0,
                ex.head(std::min<Eigen::Index>(3, ex.size())).sum());
    // pictures: the mean and the first two modes at -2, 0, 2 standard deviations
    const sphere::Grid g;
    const mesh::VertexColors colours = pipeline::node_colours(g);
    const Faces F = sphere::grid_triangulation(g);
    mesh::write_ply_colored(out + "/mean.ply", {sphere::grid_mesh_vertices(g, r.mean.surface()), F}, colours);
    // rendered from the left (TOSCA: y runs head to tail, z up): camera x = world y, y = world z
    Eigen::Matrix3d side;
    side << 0, 1, 0, 0, 0, 1, 1, 0, 0;
    std::vector<mesh::TriMesh> strip;
    for (int k = 0; k < std::min<int>(2, static_cast<int>(pca.pca.modes.size())); ++k) {
      const auto along = pipeline::mode_shapes(atlas, k, {-2, 0, 2});
      const char* tag[] = {"m2", "p0", "p2"};
      for (int t = 0; t < 3; ++t) {
        const mesh::TriMesh m{sphere::grid_mesh_vertices(g, along[static_cast<size_t>(t)]), F};
        mesh::write_ply_colored(out + "/mode" + std::to_string(k + 1) + "_" + tag[t] + ".ply", m, colours);
        strip.push_back(m);
      }
      bench::render_strip(strip, side, 200).write(out + "/mode" + std::to_string(k + 1) + ".png");
      strip.clear();
    }
    std::printf("wrote %s/mean.ply, mode{1,2}_{m2,p0,p2}.ply and mode{1,2}.png (-2, 0, +2 standard deviations)\n\n",
                out.c_str());
    std::fflush(stdout);
  }
  return 0;
}

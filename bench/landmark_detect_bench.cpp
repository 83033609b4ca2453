// Automatic landmarks on the TOSCA classes (issue 18): detection time, and how repeatable the
// detected landmarks are across the poses of a class. TOSCA's vertex k corresponds to vertex k in
// every pose of a class, which gives the truth: a pose-0 landmark at vertex v is repeated in pose
// p when p has a detected landmark within 0.05 sqrt(area) of vertex v (geodesic along the edges,
// which overestimates the surface distance by a few percent: a conservative count).
// Also times one detection on each mesh (one thread: run with OMP_NUM_THREADS=1).
// Matching (issue 18 item 3): pose 0's detected landmarks carried to every other pose by Mobius
// voting (pipeline::match_shapes); per pair the share of landmarks within 0.05 sqrt(area) of their
// true partner in the best configuration, and whether a configuration among the top five has
// them all within it ("correct in top 5").
// With --landmarks-dir DIR (e.g. datasets/landmarks/tosca), the landmarks matched are the hand-rule
// ones of DIR/CLASS.txt (vertex ids of pose 0) instead of pose 0's detected ones.
// With --pictures FILE.png, pose 0 of each class is rendered with its landmarks (red discs of
// geodesic radius 0.05 sqrt(area), the matching's tolerance) into one strip (docs/landmarks.md).
// Usage: landmark_detect_bench [--classes cat,dog,...] [--time T] [--count N] [--eigenpairs K] [--landmarks-dir DIR]
//        [--pictures FILE.png] [--poses N (the first N of each class)] [DATA_DIR]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "atlas/landmarks/hks.h"
#include "atlas/pipeline/auto_landmarks.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/report/render.h"

using namespace atlas;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::string data = ATLAS_SHARED_DATA;
  std::vector<std::string> classes = {"cat", "dog", "horse", "david"};
  landmarks::DetectOptions o;
  landmarks::MatchOptions mo;
  std::string lm_dir, pictures;
  int max_poses = 1000;
  std::vector<mesh::TriMesh> picture_meshes;
  std::vector<std::vector<report::Rgb>> picture_colours;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--time" && i + 1 < argc) o.time = std::atof(argv[++i]);
    else if (a == "--count" && i + 1 < argc) o.count = std::atoi(argv[++i]);
    else if (a == "--radius" && i + 1 < argc) o.radius = std::atof(argv[++i]);
    else if (a == "--eigenpairs" && i + 1 < argc) o.eigenpairs = std::atoi(argv[++i]);
    else if (a == "--mobius-weight" && i + 1 < argc) mo.mobius_weight = std::atof(argv[++i]);
    else if (a == "--orientation-weight" && i + 1 < argc) mo.orientation_weight = std::atof(argv[++i]);
    else if (a == "--landmarks-dir" && i + 1 < argc) lm_dir = argv[++i];
    else if (a == "--pictures" && i + 1 < argc) pictures = argv[++i];
    else if (a == "--poses" && i + 1 < argc) max_poses = std::atoi(argv[++i]);
    else if (a == "--classes" && i + 1 < argc) {
      classes.clear();
      std::stringstream ss(argv[++i]);
      for (std::string c; std::getline(ss, c, ',');) classes.push_back(c);
    } else data = a;
  }
  const std::string tosca = data + "/tosca_hires";
  if (!fs::is_directory(tosca)) {
    std::fprintf(stderr, "landmark_detect_bench: %s not found (give DATA_DIR)\n", tosca.c_str());
    return 1;
  }
  std::printf("HKS maxima, t = %g, radius %g sqrt(area), at most %d, K = %d eigenpairs\n", o.time, o.radius, o.count,
              o.eigenpairs);
  std::printf("| class | pose | vertices | landmarks | detect s | repeated from pose 0 | matched (best) | correct in top 5 | match s |\n"
              "|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
  int pairs = 0, top5 = 0;
  double matched_sum = 0;
  double all_rep = 0;
  int all_n = 0;
  for (const auto& cls : classes) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(tosca)) {
      const std::string stem = e.path().stem().string();
      if (stem.rfind(cls, 0) == 0 && stem.size() > cls.size() && std::isdigit(static_cast<unsigned char>(stem[cls.size()])))
        files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end(), [&](const std::string& a, const std::string& b) {
      return std::stoi(fs::path(a).stem().string().substr(cls.size())) < std::stoi(fs::path(b).stem().string().substr(cls.size()));
    });
    if (static_cast<int>(files.size()) > max_poses) files.resize(static_cast<size_t>(std::max(1, max_poses)));
    std::vector<int> ref;
    pipeline::MatchingShape ref_shape;
    mesh::TriMesh ref_mesh;
    std::vector<int> ref_local;  // pose 0's landmarks in its own (repaired) numbering
    double cls_rep = 0;
    int cls_n = 0;
    for (const auto& f : files) {
      const bool first = f == files.front();
      const std::string lm_file = lm_dir.empty() || !first ? "" : lm_dir + "/" + cls + ".txt";
      if (!lm_file.empty() && !fs::exists(lm_file)) {
        std::printf("| %s | (no %s: class skipped) |\n", cls.c_str(), lm_file.c_str());
        break;
      }
      const pipeline::MeshInput in = pipeline::read_mesh_input(f, lm_file);
      // the safe repair (TOSCA's meshes have holes to close) can renumber vertices: the truth is
      // kept in the file's numbering, through in.vertex_map
      const std::vector<int> to_file = pipeline::file_vertex_numbers(in);
      const pipeline::MatchingShape ms = pipeline::prepare_matching_shape(in.mesh, o);
      const landmarks::DetectedLandmarks& d = ms.detected;
      const double s = ms.seconds_spectrum;
      std::string rep = "(reference)", matched = "", correct = "", match_s = "";
      if (ref.empty()) {
        ref_local = lm_file.empty() ? d.vertices : in.landmarks.vertices();
        for (int v : ref_local) ref.push_back(to_file[static_cast<size_t>(v)]);
        ref_shape = ms;
        ref_mesh = in.mesh;
        if (!pictures.empty()) {
          // at unit area, centred, its longer horizontal side along y (the camera looks along x)
          mesh::TriMesh m = in.mesh;
          const double scale = 1 / std::sqrt(ms.area);
          const Vec3 c = 0.5 * (m.V.colwise().minCoeff() + m.V.colwise().maxCoeff()).transpose();
          m.V = ((m.V.rowwise() - c.transpose()) * scale).eval();
          const Vec3 ext = m.V.colwise().maxCoeff() - m.V.colwise().minCoeff();
          if (ext.x() > ext.y()) m.V.col(0).swap(m.V.col(1));
          std::vector<report::Rgb> col(static_cast<size_t>(m.V.rows()), report::Rgb{225, 225, 225});
          for (size_t k = 0; k < ref_local.size(); ++k) {
            const Eigen::VectorXd d = landmarks::edge_distances(in.mesh, ref_local[k], 0.05 * std::sqrt(ms.area));
            for (Eigen::Index v = 0; v < d.size(); ++v)
              if (std::isfinite(d[v])) col[static_cast<size_t>(v)] = {215, 25, 25};
          }
          picture_meshes.push_back(std::move(m));
          picture_colours.push_back(std::move(col));
        }
      } else {
        // matching pose 0's landmarks onto this pose
        const auto m0 = std::chrono::steady_clock::now();
        const landmarks::MatchResult mr = pipeline::match_shapes(ref_mesh, ref_shape, ref_local, in.mesh, ms, mo);
        const double msec = std::chrono::duration<double>(std::chrono::steady_clock::now() - m0).count();
        const double tol = 0.05 * std::sqrt(ms.area);
        std::vector<Eigen::VectorXd> truth_dist;
        for (int v_file : ref) {
          const int v = v_file >= 0 && v_file < static_cast<int>(in.vertex_map.size()) ? in.vertex_map[static_cast<size_t>(v_file)] : -1;
          truth_dist.push_back(v >= 0 ? landmarks::edge_distances(in.mesh, v, tol)
                                      : Eigen::VectorXd::Constant(in.mesh.V.rows(), std::numeric_limits<double>::infinity()));
        }
        auto within = [&](const landmarks::MatchConfiguration& c) {
          int w = 0;
          for (size_t i = 0; i < c.vertices.size(); ++i) w += std::isfinite(truth_dist[i][c.vertices[i]]);
          return w;
        };
        const int best = mr.configurations.empty() ? 0 : within(mr.configurations[0]);
        bool in_top = false;
        for (const auto& c : mr.configurations) in_top = in_top || within(c) == static_cast<int>(ref.size());
        ++pairs;
        top5 += in_top;
        matched_sum += static_cast<double>(best) / static_cast<double>(ref.size());
        char b1[64], b2[16], b3[16];
        std::snprintf(b1, sizeof b1, "%d of %zu", best, ref.size());
        std::snprintf(b2, sizeof b2, "%s", in_top ? "yes" : "no");
        std::snprintf(b3, sizeof b3, "%.2f", msec);
        matched = b1;
        correct = b2;
        match_s = b3;
        const double r = 0.05 * std::sqrt(d.spectrum.area);
        int hit = 0;
        for (int v_file : ref) {
          const int v = v_file >= 0 && v_file < static_cast<int>(in.vertex_map.size()) ? in.vertex_map[static_cast<size_t>(v_file)] : -1;
          if (v < 0) continue;  // not in this pose's mesh: counted as not repeated
          const Eigen::VectorXd dist = landmarks::edge_distances(in.mesh, v, r);
          bool near = false;
          for (int w : d.vertices) near = near || std::isfinite(dist[w]);
          hit += near;
        }
        const double frac = ref.empty() ? 0 : static_cast<double>(hit) / static_cast<double>(ref.size());
        cls_rep += frac;
        ++cls_n;
        char buf[64];
        std::snprintf(buf, sizeof buf, "%d of %zu (%.0f%%)", hit, ref.size(), 100 * frac);
        rep = buf;
      }
      std::printf("| %s | %s | %lld | %zu | %.2f | %s | %s | %s | %s |\n", cls.c_str(), fs::path(f).stem().c_str(),
                  static_cast<long long>(in.mesh.V.rows()), d.vertices.size(), s, rep.c_str(), matched.c_str(), correct.c_str(),
                  match_s.c_str());
      std::fflush(stdout);
    }
    if (cls_n) std::printf("| %s | mean | | | | %.0f%% |\n", cls.c_str(), 100 * cls_rep / cls_n);
    all_rep += cls_rep;
    all_n += cls_n;
  }
  if (all_n) std::printf("repeatability over %d poses: %.1f%%\n", all_n, 100 * all_rep / all_n);
  if (!pictures.empty() && !picture_meshes.empty()) {
    report::render_strip(picture_meshes, report::camera_from(0.6, 0.3, 180), picture_colours).write_png(pictures);
    std::printf("wrote %s\n", pictures.c_str());
  }
  if (pairs)
    std::printf("matching over %d pairs: %.1f%% of landmarks within 0.05 sqrt(area) in the best configuration; correct "
                "configuration in the top 5 for %d (%.0f%%)\n",
                pairs, 100 * matched_sum / pairs, top5, 100.0 * top5 / pairs);
  return 0;
}

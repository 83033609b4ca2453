// Dense correspondence accuracy on TOSCA classes (vertex k of one pose is vertex k of another):
// every pair of the first poses of each class is parameterised (landmarks of
// datasets/landmarks/tosca/CLASS.txt onto the first pose's layout), registered, and sampled
// vertices of A are mapped through the registration onto B. Error (Princeton protocol): heat-method
// geodesic distance on B from the mapped point to the true partner, divided by sqrt(area of B);
// also with the left/right symmetric flip allowed (the partner's mirror image counts as correct).
// The standard layout comes from the most typical pose of each set (landmarks/typical_shape.h: the
// medoid of the landmarks' geodesic distances), which is then registered onto first;
// --layout first takes the first pose instead (the protocol until 2026-12-23). With
// --auto-landmarks the first pose is the template and sets the layout.
// Usage: correspondence [--poses N] [--from K (skip the first K poses: a held-out set)] [--samples K]
//        [--layout typical|first]
//        [--classes cat,dog,horse] [--degrees 3,6,10]
//        [--grid N_THETA N_PHI] [--area-weight THETA] [--min-jacobian J] [--rel-tol R] [--feature-weight W]
//        [--feature-saturation S] [--feature-heat-time T (/ area)] [--hks-scale H (0: no HKS channels)]
//        [--hks-times T1,T2,...]
//        [--both-ways (register in both directions, keep the lower energy)]
//        [--landmarks-dir DIR (CLASS.txt files; default datasets/landmarks/tosca)] [--out DIR] [DATA_DIR]
//        [--auto-landmarks (only the first pose takes CLASS.txt; the others get its landmarks by
//         matching, pipeline/auto_landmarks.h, and the landmarks' own error is reported)]
// Defaults are the correspondence preset of docs/evaluation.md: area weight 0.5 (a more conformal
// embedding than the parameterisation's default 2), the feature term with weight 1 (landmark
// distances and three HKS channels, pipeline/feature_maps.h; --feature-weight 0 = the q-map energy
// alone) and a Jacobian floor of 0.1 (default 0.05).
// Prints a Markdown table; writes DIR/curves.csv and DIR/curves.png. A shape that fails (reading,
// repair, parameterisation) is reported as a failed row and left out; the rest of its class goes on
// (exit status 0; 1 only for bad arguments or missing data).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/mesh/closest_point.h"
#include "atlas/mesh/heat_geodesic.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/landmarks/hks.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/auto_landmarks.h"
#include "atlas/pipeline/feature_maps.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_ops.h"
#include "bench_options.h"
#include "map_points.h"
#include "png_plot.h"

using namespace atlas;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
param::ParamOptions param_options;
double feature_weight = 1;  // --feature-weight: the registration's landmark-distance feature term (0: none)
pipeline::LandmarkFeatureOptions feature_options;  // --feature-saturation S, --feature-heat-time T
pipeline::HksFeatureOptions hks_options;           // --hks-scale H (0: landmark distances only)

struct Shape {
  std::string name;
  mesh::TriMesh mesh;       // repaired
  int original_vertices = 0;
  pipeline::PreparedShape prep;  // parameterisation, normalised grid surface
  double area = 0;
  double seconds = 0;       // read + repair + parameterise
  // with --auto-landmarks: the carried landmarks' error (edge distance to the template's vertex of
  // the same number, the truth on TOSCA, / sqrt(area)) and the matching's time
  std::vector<double> landmark_error;
  double seconds_landmarks = 0;
  Eigen::MatrixXd features;  // with --feature-weight: landmark distances and HKS channels (correspondence_features)
};

// A shape: its landmarks from lm_file, or (tpl given) carried from the template by matching.
Shape load(const std::string& path, const std::string& lm_file, const sphere::Grid& g, const std::optional<Points>& targets,
           const pipeline::LandmarkTemplate* tpl = nullptr) {
  const auto t0 = Clock::now();
  Shape s;
  s.name = fs::path(path).stem().string();
  pipeline::MeshInput in = pipeline::read_mesh_input(path, tpl ? "" : lm_file);
  s.original_vertices = static_cast<int>(in.vertex_map.size());
  for (int v = 0; v < s.original_vertices; ++v)
    if (in.vertex_map[v] != v) throw std::runtime_error(path + ": repair renumbered vertices; ground truth would be lost");
  if (tpl) {
    const pipeline::CarriedLandmarks c = pipeline::carry_landmarks(*tpl, in.mesh, path);
    in.landmarks = c.set;
    s.seconds_landmarks = c.seconds;
    const double norm = std::sqrt(mesh::face_areas(in.mesh).sum());
    for (int k = 0; k < c.set.size(); ++k) {
      const int truth = tpl->landmarks.items[static_cast<size_t>(k)].vertex;
      s.landmark_error.push_back(landmarks::edge_distances(in.mesh, c.set.items[static_cast<size_t>(k)].vertex, INFINITY)[truth] / norm);
    }
  }
  s.mesh = std::move(in.mesh);
  try {
    s.prep = pipeline::prepare_shape(s.mesh, in.landmarks.vertices(), targets, g, param_options);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  s.area = mesh::face_areas(s.mesh).sum();
  if (feature_weight > 0) s.features = pipeline::correspondence_features(s.mesh, in.landmarks.vertices(), feature_options, hks_options);
  s.seconds = since(t0);
  return s;
}

// the left/right mirror partner of every vertex of the first pose (x -> -x, nearest vertex)
std::vector<int> mirror_map(const mesh::TriMesh& m, int nv) {
  const mesh::ClosestPoint cp(m);
  std::vector<int> sym(nv);
  for (int v = 0; v < nv; ++v) {
    const Vec3 p = m.V.row(v).transpose();
    const auto q = cp.query(Vec3(-p.x(), p.y(), p.z()));
    int k;
    q.bary.maxCoeff(&k);
    sym[v] = m.F(q.face, k);
  }
  return sym;
}

struct PairResult {
  std::string cls, a, b;
  double mean = 0, mean_sym = 0, mean_param = 0;
  std::vector<double> curve, curve_sym;  // fraction of samples under each threshold
  double seconds_register = 0, seconds_eval = 0;
  double energy_ratio = 0;
};

constexpr int kThresholds = 26;  // 0, 0.01, ..., 0.25
}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) {
  atlas::init_process(argv);
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "correspondence: %s\n", e.what());
    return 1;
  }
}

int run(int argc, char** argv) {
  int poses = 4, samples = 300, from = 0;
  registration::RegistrationOptions ro;
  ro.min_jacobian = 0.1;
  int n_theta = sphere::Grid::kDefaultNTheta, n_phi = sphere::Grid::kDefaultNPhi;
  double area_weight = 0.5;
  bool both_ways = false, auto_landmarks = false, typical_layout = true;
  std::vector<std::string> classes = {"cat", "dog", "horse"};
  std::string out = "out/correspondence", data = ATLAS_SHARED_DATA;
  std::string lm_dir = std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/tosca";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--poses" && i + 1 < argc) poses = std::atoi(argv[++i]);
    else if (a == "--from" && i + 1 < argc) from = std::atoi(argv[++i]);
    else if (a == "--samples" && i + 1 < argc) samples = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--landmarks-dir" && i + 1 < argc) lm_dir = argv[++i];
    else if (a == "--grid" && i + 2 < argc) {
      n_theta = std::atoi(argv[++i]);
      n_phi = std::atoi(argv[++i]);
    } else if (a == "--area-weight" && i + 1 < argc) area_weight = std::atof(argv[++i]);
    else if (a == "--min-jacobian" && i + 1 < argc) ro.min_jacobian = std::atof(argv[++i]);
    else if (a == "--both-ways") both_ways = true;
    else if (a == "--feature-weight" && i + 1 < argc) feature_weight = std::atof(argv[++i]);
    else if (a == "--feature-saturation" && i + 1 < argc) feature_options.saturation = std::atof(argv[++i]);
    else if (a == "--feature-heat-time" && i + 1 < argc) feature_options.heat_time = std::atof(argv[++i]);
    else if (a == "--hks-scale" && i + 1 < argc) hks_options.scale = std::atof(argv[++i]);
    else if (a == "--hks-times" && i + 1 < argc) {
      hks_options.times.clear();
      std::stringstream ss(argv[++i]);
      std::string t;
      while (std::getline(ss, t, ',')) hks_options.times.push_back(std::atof(t.c_str()));
    }
    else if (a == "--auto-landmarks") auto_landmarks = true;
    else if (a == "--layout" && i + 1 < argc) {
      const std::string v = argv[++i];
      if (v != "typical" && v != "first") {
        std::fprintf(stderr, "correspondence: --layout takes typical or first, not %s\n", v.c_str());
        return 1;
      }
      typical_layout = v == "typical";
    }
    else if (a == "--rel-tol" && i + 1 < argc) ro.rel_tol = std::atof(argv[++i]);
    else if (a == "--degrees" && i + 1 < argc) bench::set_degrees(ro, argv[++i]);
    else if (a == "--classes" && i + 1 < argc) {
      classes.clear();
      std::stringstream ss(argv[++i]);
      std::string c;
      while (std::getline(ss, c, ',')) classes.push_back(c);
    } else data = a;
  }
  const std::string tosca = data + "/tosca_hires";
  if (!fs::is_directory(tosca)) {
    std::fprintf(stderr, "correspondence: %s not found (give DATA_DIR)\n", tosca.c_str());
    return 1;
  }
  fs::create_directories(out);
  const sphere::Grid g(n_theta, n_phi);
  param_options.embed.area_weight = area_weight;
  std::vector<PairResult> results;
  int failed_shapes = 0;
  int landmarks_within = 0, landmarks_total = 0;  // --auto-landmarks: carried landmarks near their truth
  std::printf("| class | A | B | mean error | mean (sym. flip allowed) | %% < 0.05 | %% < 0.05 (sym) | param only | E after/before | register s | param s (A, B) |\n");
  std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& cls : classes) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(tosca)) {
      const std::string stem = e.path().stem().string();
      if (stem.rfind(cls, 0) == 0 && std::isdigit(static_cast<unsigned char>(stem[cls.size()]))) files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end(), [&](const std::string& x, const std::string& y) {
      return std::stoi(fs::path(x).stem().string().substr(cls.size())) < std::stoi(fs::path(y).stem().string().substr(cls.size()));
    });
    files.erase(files.begin(), files.begin() + std::min<size_t>(files.size(), static_cast<size_t>(std::max(0, from))));
    if (static_cast<int>(files.size()) > poses) files.resize(poses);
    if (files.size() < 2) {
      std::fprintf(stderr, "correspondence: fewer than 2 %s poses after --from %d\n", cls.c_str(), from);
      return 1;
    }
    const std::string lm_file = lm_dir + "/" + cls + ".txt";
    if (typical_layout && !auto_landmarks) {
      // the layout from the class's most typical pose (pipeline::typical_item), rotated to the
      // front: the poses after it, then those before it (a pose that cannot be read takes no part
      // and fails as a row below)
      std::vector<pipeline::AddItem> items;
      for (const auto& f : files) items.push_back({f, lm_file, cls, ""});
      const pipeline::TypicalItem t = pipeline::typical_item(items, {}, 2);
      if (t.index >= 0) {
        std::fprintf(stderr, "%s: layout from %s, the most typical pose (landmark-distance spread %.4f; first pose read: %.4f)\n",
                     cls.c_str(), fs::path(files[static_cast<size_t>(t.index)]).stem().c_str(), t.spread, t.first_spread);
        std::rotate(files.begin(), files.begin() + t.index, files.end());
      }
    }
    // a shape that cannot be read or parameterised is a failed row; the class goes on without it
    // (without its first pose, which defines the layout, the class cannot)
    std::vector<Shape> shapes;
    auto failed_row = [&](const std::string& file, const std::string& why) {
      std::printf("| %s | %s | | failed: %s |||||||\n", cls.c_str(), fs::path(file).stem().string().c_str(), why.c_str());
      std::fflush(stdout);
      ++failed_shapes;
    };
    try {
      shapes.push_back(load(files[0], lm_file, g, std::nullopt));
    } catch (const std::exception& e) {
      failed_row(files[0], e.what());
      continue;
    }
    std::optional<pipeline::LandmarkTemplate> tpl;
    if (auto_landmarks) tpl = pipeline::load_landmark_template(files[0], lm_file);
    for (size_t i = 1; i < files.size(); ++i) {
      try {
        shapes.push_back(load(files[i], lm_file, g, shapes[0].prep.param.targets, tpl ? &*tpl : nullptr));
        const Shape& s = shapes.back();
        if (tpl) {
          int within = 0;
          double mean = 0;
          for (double e : s.landmark_error) {
            within += e <= 0.05;
            mean += e / static_cast<double>(s.landmark_error.size());
          }
          landmarks_within += within;
          landmarks_total += static_cast<int>(s.landmark_error.size());
          std::fprintf(stderr, "%s: landmarks carried from %s in %.1f s: %d of %zu within 0.05 sqrt(area), mean error %.4f\n",
                       s.name.c_str(), shapes[0].name.c_str(), s.seconds_landmarks, within, s.landmark_error.size(), mean);
        }
      } catch (const std::exception& e) {
        failed_row(files[i], e.what());
      }
    }
    const int nv = shapes[0].original_vertices;
    const std::vector<int> sym = mirror_map(shapes[0].mesh, nv);
    std::mt19937 rng(12345);
    std::vector<int> pick(nv);
    for (int v = 0; v < nv; ++v) pick[v] = v;
    std::shuffle(pick.begin(), pick.end(), rng);
    pick.resize(std::min(samples, nv));
    for (size_t ia = 0; ia < shapes.size(); ++ia)
      for (size_t ib = ia + 1; ib < shapes.size(); ++ib) try {
        const Shape& A = shapes[ia];
        const Shape& B = shapes[ib];
        PairResult pr;
        pr.cls = cls;
        pr.a = A.name;
        pr.b = B.name;
        auto t0 = Clock::now();
        // register B onto A through B's mesh (normalised like its grid surface)
        const auto sbn = pipeline::normalised_mesh_source(B.mesh, B.prep.param.embedding, B.prep.normalisation);
        registration::RegistrationOptions rab = ro;
        if (feature_weight > 0)
          rab.features = pipeline::feature_term(g, A.mesh, A.prep.param.embedding, A.features, B.mesh, B.prep.param.embedding,
                                                B.features, feature_weight);
        const auto reg = registration::register_surfaces(g, A.prep.f, *sbn, A.prep.param.targets, Points(), rab);
        pr.energy_ratio = reg.final_energy / reg.initial_energy;
        // optionally also A onto B, keeping the direction with the lower final energy (no ground truth used)
        registration::RegistrationResult back;
        bool use_back = false;
        if (both_ways) {
          const auto san = pipeline::normalised_mesh_source(A.mesh, A.prep.param.embedding, A.prep.normalisation);
          registration::RegistrationOptions rba = ro;
          if (feature_weight > 0)
            rba.features = pipeline::feature_term(g, B.mesh, B.prep.param.embedding, B.features, A.mesh, A.prep.param.embedding,
                                                  A.features, feature_weight);
          back = registration::register_surfaces(g, B.prep.f, *san, B.prep.param.targets, Points(), rba);
          use_back = back.final_energy < reg.final_energy;
          if (use_back) pr.energy_ratio = back.final_energy / back.initial_energy;
        }
        pr.seconds_register = since(t0);
        t0 = Clock::now();
        // A's vertices on A's sphere -> gamma -> B's sphere -> a point of B
        Points ua(static_cast<Eigen::Index>(pick.size()), 3);
        for (size_t k = 0; k < pick.size(); ++k) ua.row(static_cast<Eigen::Index>(k)) = A.prep.param.embedding.row(pick[k]);
        const param::SphericalMesh sb(B.mesh, B.prep.param.embedding);
        const auto mapped = use_back ? bench::map_inverse(g, back.gamma, ua, sb) : bench::map_through(g, reg.gamma, ua, sb);
        const mesh::HeatGeodesic hg(B.mesh);
        const double norm = std::sqrt(B.area);
        std::vector<double> err, err_sym, err_param;
        for (size_t k = 0; k < pick.size(); ++k) {
          if (mapped[k].face < 0) continue;
          const Eigen::VectorXd d = hg.from_point(mapped[k].face, mapped[k].bary);
          const double e = std::max(0.0, d[pick[k]]) / norm;
          err.push_back(e);
          err_sym.push_back(std::min(e, std::max(0.0, d[sym[pick[k]]]) / norm));
          // the parameterisations alone (gamma = identity): where the error starts from
          Vec3 bary;
          const int face = sb.locate(ua.row(static_cast<Eigen::Index>(k)).transpose(), bary);
          if (face >= 0) err_param.push_back(std::max(0.0, hg.from_point(face, bary)[pick[k]]) / norm);
        }
        pr.seconds_eval = since(t0);
        auto summarise = [](const std::vector<double>& e, double& mean, std::vector<double>& curve) {
          mean = 0;
          for (double x : e) mean += x;
          mean /= static_cast<double>(e.size());
          curve.assign(kThresholds, 0);
          for (int t = 0; t < kThresholds; ++t)
            for (double x : e) curve[t] += x <= 0.01 * t ? 1.0 / static_cast<double>(e.size()) : 0;
        };
        summarise(err, pr.mean, pr.curve);
        summarise(err_sym, pr.mean_sym, pr.curve_sym);
        std::vector<double> unused;
        summarise(err_param, pr.mean_param, unused);
        std::printf("| %s | %s | %s | %.4f | %.4f | %.1f | %.1f | %.4f | %.3f | %.2f | %.1f, %.1f |\n", cls.c_str(), pr.a.c_str(),
                    pr.b.c_str(), pr.mean, pr.mean_sym, 100 * pr.curve[5], 100 * pr.curve_sym[5], pr.mean_param, pr.energy_ratio,
                    pr.seconds_register, A.seconds, B.seconds);
        std::fflush(stdout);
        results.push_back(pr);
      } catch (const std::exception& e) {  // a failed pair is a row too
        std::printf("| %s | %s | %s | failed: %s |||||||\n", cls.c_str(), shapes[ia].name.c_str(), shapes[ib].name.c_str(), e.what());
        std::fflush(stdout);
        ++failed_shapes;
      }
  }
  // per class: mean of the per-pair means, and pooled curves
  std::printf("\n| class | pairs | mean of pair means | with sym. flip | pooled %% < 0.05 | pooled %% < 0.05 (sym) |\n|---|---:|---:|---:|---:|---:|\n");
  FILE* csv = std::fopen((out + "/curves.csv").c_str(), "w");
  std::fprintf(csv, "class,variant");
  for (int t = 0; t < kThresholds; ++t) std::fprintf(csv, ",%.2f", 0.01 * t);
  std::fprintf(csv, "\n");
  bench::Plot plot(640, 480);
  const std::array<std::uint8_t, 3> colours[3] = {{200, 30, 30}, {30, 120, 200}, {30, 160, 60}};
  auto X = [](double t) { return 60 + t / 0.25 * 560; };
  auto Y = [](double f) { return 440 - f * 400; };
  plot.line(X(0), Y(0), X(0.25), Y(0), {0, 0, 0});
  plot.line(X(0), Y(0), X(0), Y(1), {0, 0, 0});
  for (int t = 1; t <= 5; ++t) plot.line(X(0.05 * t), Y(0), X(0.05 * t), Y(0) + 6, {0, 0, 0});
  for (int t = 1; t <= 4; ++t) plot.line(X(0), Y(0.25 * t), X(0) - 6, Y(0.25 * t), {0, 0, 0});
  for (size_t c = 0; c < classes.size(); ++c) {
    std::vector<double> curve(kThresholds, 0), curve_sym(kThresholds, 0);
    double m = 0, ms = 0;
    int n = 0;
    for (const auto& r : results)
      if (r.cls == classes[c]) {
        m += r.mean;
        ms += r.mean_sym;
        for (int t = 0; t < kThresholds; ++t) {
          curve[t] += r.curve[t];
          curve_sym[t] += r.curve_sym[t];
        }
        ++n;
      }
    if (n == 0) continue;
    for (int t = 0; t < kThresholds; ++t) {
      curve[t] /= n;
      curve_sym[t] /= n;
    }
    std::printf("| %s | %d | %.4f | %.4f | %.1f | %.1f |\n", classes[c].c_str(), n, m / n, ms / n, 100 * curve[5], 100 * curve_sym[5]);
    for (int v = 0; v < 2; ++v) {
      const auto& cu = v ? curve_sym : curve;
      std::fprintf(csv, "%s,%s", classes[c].c_str(), v ? "sym" : "plain");
      for (double x : cu) std::fprintf(csv, ",%.4f", x);
      std::fprintf(csv, "\n");
      for (int t = 1; t < kThresholds; ++t)
        plot.line(X(0.01 * (t - 1)), Y(cu[t - 1]), X(0.01 * t), Y(cu[t]),
                  colours[classes[c] == "cat" ? 0 : classes[c] == "dog" ? 1 : 2], v ? 1 : 3);
    }
  }
  std::fclose(csv);
  plot.write(out + "/curves.png");
  if (auto_landmarks)
    std::printf("\nlandmarks: the first pose of each class from its CLASS.txt, the others carried by matching: %d of %d "
                "(%.0f%%) within 0.05 sqrt(area) of their true vertex\n",
                landmarks_within, landmarks_total, landmarks_total ? 100.0 * landmarks_within / landmarks_total : 0.0);
  if (failed_shapes > 0)
    std::printf("\n%d shape(s) or pair(s) failed (rows above); they are left out of the class figures\n", failed_shapes);
  std::printf("\nwrote %s/curves.csv and %s/curves.png (x: error 0..0.25 of sqrt(area); y: fraction of points; "
              "red cat, blue dog, green horse; thick: plain, thin: symmetric flip allowed)\n", out.c_str(), out.c_str());
  return 0;
}

// Spherical parameterisation of real meshes: the acceptance levels on the meshes it names.
// (The table over every shared mesh comes from bench/param_bench; see docs/parameterisation.md.)
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/heat_geodesic.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/pipeline/feature_maps.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_ops.h"
#include "far_landmarks.h"
#include "test_support.h"

using namespace atlas;

namespace {
mesh::TriMesh load(const std::string& path) {
  mesh::TriMesh m = mesh::read_mesh(path);
  const auto rep = mesh::check_mesh(m);
  REQUIRE(rep.verdict != mesh::Verdict::NotUsable);
  if (rep.verdict == mesh::Verdict::Repairable) m = mesh::repair_mesh(m).mesh;
  return m;
}
}  // namespace

TEST_CASE("real meshes parameterise without flips and resample faithfully", "[param][data]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  for (const char* name : {"tosca_hires/cat0.off", "tosca_hires/horse0.off", "misc_smgtkn/gorilla.off",
                           "cgal_genus0/armadillo.off"}) {
    const mesh::TriMesh m = load(data + "/" + name);
    const auto r = param::parameterise_shape(m, {}, std::nullopt, g);
    INFO(name << ": " << m.V.rows() << " vertices, " << r.seconds_embed << " s; distortion " << r.distortion.mean_abs_log
              << "; fidelity mean " << r.fidelity.mean << " p95 " << r.fidelity.p95);
    CHECK(r.distortion.flipped == 0);
    // acceptance: two-sided mean <= 0.5% and 95th percentile <= 2% of the diagonal (measured
    // 0.07-0.10% and 0.27-0.45%)
    CHECK(r.fidelity.mean < 5e-3);
    CHECK(r.fidelity.p95 < 2e-2);
  }
}

TEST_CASE("SHREC'07 model 4 has less area distortion than the authors' Praun-Hoppe tool", "[param][data]") {
  ATLAS_REQUIRE_DATA(data);
  const mesh::TriMesh m = load(data + "/shrec07_laga_sample/4.off");
  const auto r = param::parameterise_shape(m, {}, std::nullopt, sphere::Grid());
  INFO("mean |log area ratio| " << r.distortion.mean_abs_log << ", percentiles " << r.distortion.p5 << " / "
                                << r.distortion.p50 << " / " << r.distortion.p95);
  CHECK(r.distortion.flipped == 0);
  // the authors' tool: 0.74 (percentiles -2.11 / -0.38 / +0.98); the issue asks for at most 0.5
  CHECK(r.distortion.mean_abs_log <= 0.5);
}

TEST_CASE("TOSCA poses parameterise with their landmarks sent to the first pose's layout", "[param][data]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  // vertex ids correspond across TOSCA poses; four ids spread over the horse
  const std::vector<int> lm = {100, 5000, 12000, 17000};
  const auto first = param::parameterise_shape(load(data + "/tosca_hires/horse0.off"), lm, std::nullopt, g);
  REQUIRE(first.distortion.flipped == 0);
  for (const char* pose : {"horse5", "horse7", "horse10"}) {
    const auto r = param::parameterise_shape(load(data + "/tosca_hires/" + std::string(pose) + ".off"), lm, first.targets, g);
    INFO(pose << ": landmark move " << r.max_landmark_move << ", error " << r.landmark_error);
    CHECK(r.distortion.flipped == 0);
    CHECK(r.landmark_error < 1e-10);
  }
}

namespace {
// Dense correspondence of two poses of one TOSCA class against the ground truth (vertex k of A is
// vertex k of B), as docs/evaluation.md measures it: both parameterised with area weight 0.5 and
// the class's 8 recorded landmarks, B registered onto A through its mesh with `ro` (and the
// landmark-distance feature term of weight `feature_weight`). Mean error over 100 fixed, spread
// vertices: heat-method geodesic on B from the mapped point to the true partner, / sqrt(area of B).
// Also the error of the parameterisations alone (gamma = identity).
struct CorrespondenceError {
  double registered = 0, param_only = 0, energy_ratio = 0;
};
CorrespondenceError tosca_correspondence(const std::string& data, const std::string& cls, const std::string& pose_a,
                                         const std::string& pose_b, const registration::RegistrationOptions& ro,
                                         double feature_weight) {
  const sphere::Grid g;
  const mesh::TriMesh a = load(data + "/tosca_hires/" + pose_a + ".off"), b = load(data + "/tosca_hires/" + pose_b + ".off");
  const auto lm = landmarks::read_landmarks(std::string(ATLAS_TEST_SOURCE_DIR) + "/../datasets/landmarks/tosca/" + cls + ".txt", a);
  REQUIRE(lm.size() == 8);
  param::ParamOptions po;
  po.embed.area_weight = 0.5;
  const auto pa = param::parameterise_shape(a, lm.vertices(), std::nullopt, g, po);
  const auto pb = param::parameterise_shape(b, lm.vertices(), pa.targets, g, po);
  qmap::Normalisation nb;
  const Points fa = qmap::normalise(g, pa.samples);
  (void)qmap::normalise(g, pb.samples, &nb);
  mesh::TriMesh bn = b;
  bn.V = nb.apply(bn.V);
  const param::SphericalMesh sbn(bn, pb.embedding);
  registration::RegistrationOptions o = ro;
  if (feature_weight > 0)
    o.features = pipeline::feature_term(g, a, pa.embedding, pipeline::correspondence_features(a, lm.vertices()), b, pb.embedding,
                                        pipeline::correspondence_features(b, lm.vertices()), feature_weight);
  const auto reg = registration::register_surfaces(g, fa, sbn, pa.targets, Points(), o);
  CHECK(reg.final_energy < reg.initial_energy);
  Points ua(100, 3);
  std::vector<int> ids;
  for (int k = 0; k < 100; ++k) {
    ids.push_back((k * 2791 + 17) % static_cast<int>(a.V.rows()));  // spread, fixed
    ua.row(k) = pa.embedding.row(ids.back());
  }
  const Points ub = sphere::interpolate(g, reg.gamma, ua);
  const param::SphericalMesh sb(b, pb.embedding);
  const mesh::HeatGeodesic hg(b);
  const double norm = std::sqrt(mesh::face_areas(b).sum());
  CorrespondenceError out;
  for (int k = 0; k < 100; ++k) {
    Vec3 bary;
    int f = sb.locate(ub.row(k).transpose().normalized(), bary);
    REQUIRE(f >= 0);
    out.registered += std::max(0.0, hg.from_point(f, bary)[ids[static_cast<size_t>(k)]]) / norm / 100;
    f = sb.locate(ua.row(k).transpose(), bary);
    REQUIRE(f >= 0);
    out.param_only += std::max(0.0, hg.from_point(f, bary)[ids[static_cast<size_t>(k)]]) / norm / 100;
  }
  out.energy_ratio = reg.final_energy / reg.initial_energy;
  return out;
}
}  // namespace

// cat0 -> cat1 with the q-map energy alone (Jacobian floor 0.3, the evaluation's preset before the
// feature term). Measured 0.026 here (the benchmark's 300 random vertices: 0.028); the defaults
// (area weight 2, floor 0.05) give 0.043 on the same vertices. The bound 0.036 lies between: it
// catches a return to the old figure and leaves 4 standard errors of the 100-sample mean (about
// 0.0025) above the measured one.
TEST_CASE("TOSCA cat0 -> cat1: dense correspondence within the paper's level", "[param][data][registration]") {
  ATLAS_REQUIRE_DATA(data);
  registration::RegistrationOptions ro;
  ro.min_jacobian = 0.3;
  const CorrespondenceError e = tosca_correspondence(data, "cat", "cat0", "cat1", ro, 0);
  INFO("mean error " << e.registered << ", E after/before " << e.energy_ratio);
  CHECK(e.registered < 0.036);
}

// Issue 16: the registration must improve on the parameterisation. horse0 -> horse5 is the pair
// where the q-map energy alone made it worst (docs/evaluation.md: 0.029 from the parameterisations,
// 0.045 after registering): the energy slides points along the bent legs. With the
// feature term (landmark distances and HKS channels, weight 1, floor 0.1: the correspondence
// preset) the benchmark measured 0.020 on 300 samples; this test measures 0.018.
// Bounds: at least 15% below the parameterisations alone (the issue asks 10% per class) and below
// the q-map registration at the same floor; both differences are several standard errors of a
// 100-sample mean (about 0.002).
TEST_CASE("TOSCA horse0 -> horse5: the feature term makes the registration beat the parameterisation", "[param][data][registration]") {
  ATLAS_REQUIRE_DATA(data);
  registration::RegistrationOptions ro;
  ro.min_jacobian = 0.1;
  const CorrespondenceError plain = tosca_correspondence(data, "horse", "horse0", "horse5", ro, 0);
  const CorrespondenceError feat = tosca_correspondence(data, "horse", "horse0", "horse5", ro, 1.0);
  WARN("horse0 -> horse5, mean error on 100 vertices: parameterisations alone " << feat.param_only << ", q-map registration "
       << plain.registered << ", with the feature term " << feat.registered);
  CHECK(feat.param_only == plain.param_only);
  CHECK(feat.registered < 0.85 * feat.param_only);
  CHECK(feat.registered < plain.registered);
}

// Issue 16, first acceptance point: every CGAL genus-0 mesh with 6 far-apart landmarks
// (farthest-point sampling, the first at the vertex of largest x), each sent to the first mesh's
// layout (landmarks that do not correspond: the hardest case), with 0 flipped faces and the
// landmarks exactly on the targets. Measured (docs/parameterisation.md): all 15 (bunny00, camel,
// cow and triceratops through the untangling path, the others by the staged warp). The failures,
// if any, are printed.
TEST_CASE("every CGAL genus-0 mesh takes 6 far-apart landmarks onto the first mesh's layout", "[param][data]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(data + "/cgal_genus0"))
    if (e.path().extension() == ".off") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 2);
  param::ParamOptions po;
  po.fidelity = false;
  std::optional<Points> targets;
  std::vector<std::string> failures;
  for (const auto& f : files) {
    const mesh::TriMesh m = load(f);
    const std::vector<int> lm = test::farthest_point_landmarks(m, 6);
    INFO(f);
    try {
      const auto r = param::parameterise_shape(m, lm, targets, g, po);
      INFO("flow legs " << r.embed_stats.flow_legs << ", mean |log area| " << r.distortion.mean_abs_log);
      CHECK(r.distortion.flipped == 0);
      CHECK(r.landmark_error < 1e-12);
      if (!targets) targets = r.targets;
    } catch (const std::exception& e) {
      failures.push_back(std::filesystem::path(f).stem().string() + ": " + e.what());
    }
  }
  for (const auto& msg : failures) WARN("not placed: " << msg);
  CHECK(failures.empty());
}

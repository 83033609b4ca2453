// Spherical parameterisation of real meshes: the acceptance levels on the meshes it names.
// (The table over every shared mesh comes from bench/param_bench; see docs/parameterisation.md.)
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/prepare/parameterize_shape.h"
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

TEST_CASE("real meshes parameterise without flips and resample faithfully", "[param][real]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  for (const char* name : {"tosca_hires/cat0.off", "tosca_hires/horse0.off", "misc_smgtkn/gorilla.off",
                           "cgal_genus0/armadillo.off"}) {
    const mesh::TriMesh m = load(data + "/" + name);
    const auto r = prepare::parameterize_shape(m, {}, std::nullopt, g);
    INFO(name << ": " << m.V.rows() << " vertices, " << r.seconds_embed << " s; distortion " << r.distortion.mean_abs_log
              << "; fidelity mean " << r.fidelity.mean << " p95 " << r.fidelity.p95);
    CHECK(r.distortion.flipped == 0);
    // acceptance: two-sided mean <= 0.5% and 95th percentile <= 2% of the diagonal (measured
    // 0.07-0.10% and 0.27-0.45%)
    CHECK(r.fidelity.mean < 5e-3);
    CHECK(r.fidelity.p95 < 2e-2);
  }
}

TEST_CASE("SHREC'07 model 4 has less area distortion than the authors' Praun-Hoppe tool", "[param][real]") {
  ATLAS_REQUIRE_DATA(data);
  const mesh::TriMesh m = load(data + "/shrec07_laga_sample/4.off");
  const auto r = prepare::parameterize_shape(m, {}, std::nullopt, sphere::Grid());
  INFO("mean |log area ratio| " << r.distortion.mean_abs_log << ", percentiles " << r.distortion.p5 << " / "
                                << r.distortion.p50 << " / " << r.distortion.p95);
  CHECK(r.distortion.flipped == 0);
  // the authors' tool: 0.74 (percentiles -2.11 / -0.38 / +0.98); the issue asks for at most 0.5
  CHECK(r.distortion.mean_abs_log <= 0.5);
}

TEST_CASE("TOSCA poses parameterise with their landmarks sent to the first pose's layout", "[param][real]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  // vertex ids correspond across TOSCA poses; four ids spread over the horse
  const std::vector<int> lm = {100, 5000, 12000, 17000};
  const auto first = prepare::parameterize_shape(load(data + "/tosca_hires/horse0.off"), lm, std::nullopt, g);
  REQUIRE(first.distortion.flipped == 0);
  for (const char* pose : {"horse5", "horse7", "horse10"}) {
    const auto r = prepare::parameterize_shape(load(data + "/tosca_hires/" + std::string(pose) + ".off"), lm, first.targets, g);
    INFO(pose << ": landmark move " << r.max_landmark_move << ", error " << r.landmark_error);
    CHECK(r.distortion.flipped == 0);
    CHECK(r.landmark_error < 1e-10);
  }
}

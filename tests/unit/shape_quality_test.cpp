// The per-shape quality table (report/shape_quality.h): the minimum Jacobian of each shape's
// registration onto its class mean against planted re-parameterisations whose area ratio is known
// in closed form, the final energy and distance read back, and the worst-first order.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/sha256.h"
#include "atlas/report/shape_quality.h"
#include "atlas/sphere/grid.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {

// the identity and rotations keep every cell's signed area: 1 up to rounding
constexpr double kExactRatio = 1e-12;
// the grid's cells see the continuous area ratio 1 + a cos 2 phi of the warp below through their
// corners: the smallest cell ratio is 1 - a cos(dphi) sin(dphi) / dphi (the cell straddling the
// minimum), within a x 0.5% of 1 - a on 72 columns
constexpr double kCellRatio = 0.01;

// phi -> phi + (a / 2) sin 2 phi at every node (theta kept): a longitude warp whose area ratio is
// d phi' / d phi = 1 + a cos 2 phi, smallest 1 - a at phi = pi / 2 (a diffeomorphism for a < 1)
Points longitude_warp(const sphere::Grid& g, double a) {
  Points out = g.points();
  for (Eigen::Index k = 0; k < out.rows(); ++k) {
    const double x = out(k, 0), y = out(k, 1), rho = std::hypot(x, y);
    const double p = std::atan2(y, x), q = p + 0.5 * a * std::sin(2 * p);
    out(k, 0) = rho * std::cos(q);
    out(k, 1) = rho * std::sin(q);
  }
  return out;
}

io::ShapeRecord shape(int i) {
  const auto star = synth::star_shape({4, 0.2, static_cast<std::uint64_t>(i)});
  const auto sm = synth::sample_mesh(star, 1);
  io::ShapeRecord s;
  s.name = "star" + std::to_string(i);
  s.label = "star";
  s.source_path = s.name + ".off";
  s.sha256 = sha256_hex(s.name);
  s.mesh = sm.mesh;
  s.landmark_vertices = sm.landmark_vertices;
  s.landmark_names = star.landmark_names;
  s.landmark_points = star.landmarks();
  return s;
}

}  // namespace

TEST_CASE("shape quality: minimum Jacobian of planted warps", "[report]") {
  const sphere::Grid g(36, 72);
  const std::string path = test::output_dir("shape_quality") + "/q.h5";
  fs::remove(path);
  io::AtlasWriter::create(path, g);
  // four shapes, each registered onto the mean "star" by a planted gamma
  const double rot_angle = 0.7;
  Rotation R;
  R = Eigen::AngleAxisd(rot_angle, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const std::vector<Points> gammas = {g.points(), (g.points() * R.transpose()).eval(), longitude_warp(g, 0.4),
                                      longitude_warp(g, 0.95)};
  const std::vector<double> truth = {1.0, 1.0, 1 - 0.4, 1 - 0.95};
  const std::vector<double> tolerance = {kExactRatio, kExactRatio, kCellRatio, kCellRatio};
  const std::vector<double> to_mean = {0.1, 0.4, 0.3, 0.2};
  std::vector<std::string> ids;
  {
    io::AtlasWriter w(path);
    for (int i = 0; i < 4; ++i) ids.push_back(w.add_shape(shape(i)));
    io::MeanRecord m;
    m.name = "star";
    m.surface = g.points();
    m.shape_ids = ids;
    m.distances = Eigen::Map<const Eigen::VectorXd>(to_mean.data(), 4);
    m.shooting.assign(4, Points::Zero(g.size(), 3));
    m.sum_squares = m.gradient_norm = m.step = Eigen::VectorXd::Zero(1);
    m.status = "converged";
    w.put_mean(m);
    for (int i = 0; i < 4; ++i) {
      io::RegistrationRecord reg;
      reg.fixed = io::mean_key("star");
      reg.moving = ids[static_cast<size_t>(i)];
      reg.gamma = gammas[static_cast<size_t>(i)];
      reg.energy = Eigen::Vector2d(2.0 + i, 1.0 + i);
      reg.status = "converged";
      w.put_registration(reg);
    }
    w.commit();
  }
  const auto rows = report::shape_quality(io::AtlasReader(path));
  REQUIRE(rows.size() == 4);
  for (const auto& q : rows) {
    const size_t i = static_cast<size_t>(std::find(ids.begin(), ids.end(), q.id) - ids.begin());
    REQUIRE(i < 4);
    INFO("shape " << i << ": minimum Jacobian " << q.min_jacobian << ", truth " << truth[i]);
    CHECK(std::abs(q.min_jacobian - truth[i]) <= tolerance[i]);
    CHECK(q.mean == "star");
    CHECK(q.to_mean == to_mean[i]);
    CHECK(q.energy == 1.0 + static_cast<double>(i));
  }
  // worst first: the near fold (0.05 < kLowJacobian) leads, then by distance to the mean
  CHECK(rows[0].id == ids[3]);
  CHECK(rows[0].low_jacobian());
  CHECK(rows[1].id == ids[1]);
  CHECK(rows[2].id == ids[2]);
  CHECK(rows[3].id == ids[0]);
  CHECK_FALSE(rows[1].low_jacobian());
}

TEST_CASE("shape quality: no mean gives no figures", "[report]") {
  const sphere::Grid g(12, 24);
  const std::string path = test::output_dir("shape_quality_none") + "/none.h5";
  fs::remove(path);
  io::AtlasWriter::create(path, g);
  {
    io::AtlasWriter w(path);
    w.add_shape(shape(1));
    w.add_shape(shape(2));
    w.commit();
  }
  const auto rows = report::shape_quality(io::AtlasReader(path));
  REQUIRE(rows.size() == 2);
  for (const auto& q : rows) {
    CHECK(q.mean.empty());
    CHECK(std::isnan(q.to_mean));
    CHECK(std::isnan(q.min_jacobian));
    CHECK_FALSE(q.low_jacobian());
  }
  CHECK(rows[0].name == "star1");  // atlas order kept
}

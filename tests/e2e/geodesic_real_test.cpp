// Distances between real shapes (../shared/data/elasticMetrics_50x99): the triangle inequality on
// every triple of four shapes, invariance under a rotation and a re-parameterisation of one of
// them, and the agreement of the two one-way registrations.
#include "atlas/qmap/procrustes.h"
#include "atlas/shape_space/shape_distance.h"
#include "em_pairs.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("real shapes: the distance is a metric, invariant under rotation and re-parameterisation", "[e2e][geodesic][data][slow]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  const std::vector<std::string> names = {"cat1", "cat2", "hand4", "hand5"};
  std::vector<Points> f;
  for (const auto& n : names) f.push_back(test::load_em(data, test::source_dir() + "/..", n, g).f);
  const int n = static_cast<int>(f.size());
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) D(i, j) = D(j, i) = shape_space::shape_distance(g, f[i], f[j]).distance;
  int violations = 0;
  double worst = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if (i != j && j != k && i != k) {
          const double r = D(i, k) / (D(i, j) + D(j, k));
          worst = std::max(worst, r);
          if (r > 1.0) ++violations;
        }
  std::ostringstream table;
  table << D;
  WARN("distance matrix (" << names.size() << " shapes):\n" << table.str() << "\nworst d(i,k)/(d(i,j)+d(j,k)) = " << worst);
  CHECK(violations == 0);
  // the same distance to a rotated, re-parameterised copy of cat2: a random rotation in space and
  // a rotation of the parameter domain by 20 grid columns about the pole axis (50 degrees), which
  // permutes the grid nodes, so no resampling changes the surface. The registration must undo it
  // (without landmarks: the icosahedral search, then descent) up to landing in a nearby local
  // minimum: measured 0.76% shorter; 2% fails a registration that does not undo it.
  const int shift = 20;
  Points moved(g.size(), 3);
  for (int i = 0; i < g.n_theta(); ++i)
    for (int j = 0; j < g.n_phi(); ++j) moved.row(g.index(i, j)) = f[1].row(g.index(i, (j + shift) % g.n_phi()));
  const Rotation O = Eigen::AngleAxisd(1.1, Vec3(0.3, -1, 0.5).normalized()).toRotationMatrix();
  moved = qmap::rotate(O, moved);
  const double d_moved = shape_space::shape_distance(g, f[0], moved).distance;
  WARN("d(cat1, cat2) = " << D(0, 1) << "; to cat2 rotated and re-parameterised: " << d_moved << " ("
                          << 100 * (d_moved / D(0, 1) - 1) << "%)");
  CHECK(std::abs(d_moved - D(0, 1)) <= 0.02 * D(0, 1));
  // the two one-way registrations are independent computations of the same infimum: on these
  // pairs they agree to 2-6% (docs/geodesics.md); 10% fails a registration that goes astray
  shape_space::DistanceOptions one_way;
  one_way.symmetric = false;
  for (auto [i, j] : {std::pair{0, 1}, {2, 3}}) {
    const double a = shape_space::shape_distance(g, f[i], f[j], one_way).distance;
    const double b = shape_space::shape_distance(g, f[j], f[i], one_way).distance;
    WARN(names[i] << "-" << names[j] << ": symmetric " << D(i, j) << ", one-way " << a << " and " << b << " ("
                  << 100 * std::abs(a - b) / std::min(a, b) << "% apart)");
    CHECK(std::abs(a - b) <= 0.10 * std::min(a, b));
    CHECK(D(i, j) <= std::max(a, b));
  }
}

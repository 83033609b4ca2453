// Distances between real shapes: symmetry on the pairs, the triangle inequality on all triples of
// six shapes (cats, horses, hands of ../shared/data/elasticMetrics_50x99).
#include "atlas/shape_space/shape_distance.h"
#include "em_pairs.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("real shapes: symmetric distances and the triangle inequality", "[e2e][geodesic][data][slow]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  const std::vector<std::string> names = {"cat1", "cat2", "horse0", "horse2", "hand4", "hand5"};
  std::vector<Points> f;
  for (const auto& n : names) f.push_back(test::load_em(data, test::source_dir() + "/..", n, g).f);
  const int n = static_cast<int>(f.size());
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) D(i, j) = D(j, i) = shape_space::shape_distance(g, f[i], f[j]).distance;
  // symmetry on the three pairs: both orders computed independently
  for (auto [i, j] : {std::pair{0, 1}, {2, 3}, {4, 5}}) {
    const double back = shape_space::shape_distance(g, f[j], f[i]).distance;
    shape_space::DistanceOptions one_way;
    one_way.symmetric = false;
    const double a = shape_space::shape_distance(g, f[i], f[j], one_way).distance;
    const double b = shape_space::shape_distance(g, f[j], f[i], one_way).distance;
    WARN(names[i] << "-" << names[j] << ": d = " << D(i, j) << ", reversed " << back << "; one-way registration "
                  << a << " vs " << b << " (" << 100 * std::abs(a - b) / std::min(a, b) << "% apart)");
    CHECK(std::abs(D(i, j) - back) <= 0.02 * D(i, j));
  }
  int violations = 0;
  double worst = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if (i != j && j != k && i != k) {
          const double r = D(i, k) / (D(i, j) + D(j, k));
          worst = std::max(worst, r);
          if (r > 1.01) {
            ++violations;
            WARN("triangle violation: d(" << names[i] << "," << names[k] << ") = " << D(i, k) << " > 1.01 ("
                                          << D(i, j) << " + " << D(j, k) << ")");
          }
        }
  std::ostringstream table;
  table << D;
  WARN("distance matrix (" << names.size() << " shapes):\n" << table.str() << "\nworst d(i,k)/(d(i,j)+d(j,k)) = " << worst);
  CHECK(violations == 0);
}

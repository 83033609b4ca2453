// The exp and log maps on real shapes (../shared/data/elasticMetrics_50x99): exp(log(f)) returns
// the registered f.
#include "atlas/qmap/surface.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/log_map.h"
#include "atlas/shape_space/tangent_space.h"
#include "atlas/sphere/grid_ops.h"
#include "em_pairs.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("real pairs: exp(log(f)) returns the registered f", "[shape_space][data][slow]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  // tolerances: measured 2.6e-6 (hands) and 3.8e-6 (cats) of the distance with the log preset
  // (paths in the pre-shape space, a 1e-12 relative-change rule); 1e-4 leaves a factor ~30 for
  // other summation orders and thread counts
  for (auto [a, b, tol] : {std::tuple{"hand4", "hand5", 1e-4}, {"cat1", "cat2", 1e-4}}) {
    const auto mu = shape_space::PreShape(g, test::load_em(data, test::source_dir() + "/..", a, g).f);
    const auto f = shape_space::PreShape(g, test::load_em(data, test::source_dir() + "/..", b, g).f);
    const shape_space::LogResult lg = shape_space::log_map(mu, f);
    CHECK(shape_space::norm(mu, lg.v) == Approx(lg.distance).epsilon(1e-10));
    const shape_space::ExpResult e = shape_space::exp_map(mu, lg.v, shape_space::ExpOptions::matching(shape_space::LogOptions().path));
    const double err = sphere::norm(g, qmap::q_map(g, e.f) - qmap::q_map(g, lg.registered)) / lg.distance;
    WARN(a << "-" << b << ": d = " << lg.distance << " (registration " << lg.registration.seconds << " s, straightening "
           << lg.path.iterations << " iterations, " << lg.path.seconds << " s); exp " << shape_space::to_string(e.status)
           << " in " << e.seconds << " s (" << e.shots << " shots), misses the registered f by " << err << " of d");
    CHECK(e.status == shape_space::ExpStatus::Converged);
    CHECK(err < tol);
  }
}

// Registration of real pairs from ../shared/data/elasticMetrics_50x99 (resampled from their
// 50 x 99 pole-including layout to the default grid), without landmarks (icosahedral search) and
// with the hand-picked limb-tip landmarks of datasets/landmarks/elasticMetrics.
#include "atlas/sphere/landmark_layout.h"
#include "em_pairs.h"
#include "test_support.h"

using namespace atlas;

TEST_CASE("real pairs: E falls by at least half, with and without landmarks", "[e2e][registration][data]") {
  ATLAS_REQUIRE_DATA(data);
  const sphere::Grid g;
  for (auto [a, b] : {std::pair{"cat1", "cat2"}, {"horse0", "horse2"}, {"hand4", "hand5"}}) {
    const auto A = test::load_em(data, test::source_dir() + "/..", a, g);
    const auto B = test::load_em(data, test::source_dir() + "/..", b, g);
    REQUIRE(A.lm_names == B.lm_names);
    const auto u = test::register_unconstrained(g, A, B);
    const auto l = test::register_landmarks(g, A, B);
    WARN(a << "-" << b << ": unconstrained E " << u.before << " -> " << u.result.final_energy << " ("
           << u.result.seconds << " s, " << u.result.iterations << " steps); landmarks E " << l.before << " -> "
           << l.result.final_energy << " (" << l.result.seconds << " s, " << l.result.iterations << " steps)");
    CHECK(u.result.final_energy <= 0.5 * u.before);
    CHECK(l.result.final_energy <= 0.5 * l.before);
    CHECK(u.result.min_jacobian > 0);
    CHECK(l.result.min_jacobian > 0);
    // the landmark run holds the landmarks: B was resampled through the warp that puts its
    // landmarks at the standard positions, and gamma keeps those nodes fixed exactly
    const Points S = sphere::layout_from_positions(g, A.lm_dirs);
    const auto nodes = sphere::node_indices(g, S);
    for (size_t k = 0; k < nodes.size(); ++k) CHECK((l.result.gamma.row(nodes[k]) - S.row(k)).norm() <= 1e-12);
  }
}

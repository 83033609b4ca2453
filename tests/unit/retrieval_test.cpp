// Retrieval (stats/retrieval.h): on synthetic creatures with a planted configuration (variants
// near the query and far from it), the pruned top K equals the brute-force ranking bit for bit,
// every lower bound is below its distance, the far variants skip their geodesics, the staged
// distance is shape_space::shape_distance's, and the thread count changes nothing.
#include <omp.h>

#include <cmath>

#include "atlas/core/threads.h"
#include "atlas/shape_space/shape_distance.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/stats/retrieval.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
using shape_space::PreShape;

namespace {

// A creature on the grid with its six landmarks sent to `standard` (the landmark warp, as the
// pipeline does for grid surfaces).
PreShape landmarked_creature(const std::shared_ptr<const sphere::Grid>& g, const Points& standard,
                             const synth::CreatureOptions& o) {
  const auto shape = synth::creature(o);
  return shape_space::warp_to_layout(g, synth::sample_grid(*g, shape), shape.landmark_params, standard);
}

struct Planted {
  std::shared_ptr<const sphere::Grid> grid = std::make_shared<const sphere::Grid>(24, 48);
  Points standard;
  PreShape query;
  std::vector<PreShape> candidates;  // near, far, near, far, ... (interleaved: the order does not help)
  std::vector<bool> far;
};

Planted planted() {
  auto g = std::make_shared<const sphere::Grid>(24, 48);
  const auto base = synth::creature();
  const Points S = sphere::layout_from_positions(*g, base.landmark_params, base.mirror_pairs);
  synth::CreatureOptions q;
  std::vector<synth::CreatureOptions> near(3, q), farv(3, q);
  near[0].leg_bend_deg = {20, 15, -15, -15};
  near[1].tail_bend_deg = 36;
  near[2].neck_bend_deg = 6;
  farv[0].leg_length = 1.7;
  farv[0].thickness = 1.4;
  farv[1].tail_length = 0.2;
  farv[1].neck_length = 1.0;
  farv[1].leg_bend_deg = {70, 70, -70, -70};
  farv[2].body = {1.0, 0.7, 0.25};
  farv[2].leg_length = 0.5;
  Planted p{g, S, landmarked_creature(g, S, q), {}, {}};
  for (int i = 0; i < 3; ++i) {
    p.candidates.push_back(landmarked_creature(g, S, farv[static_cast<size_t>(i)]));
    p.far.push_back(true);
    p.candidates.push_back(landmarked_creature(g, S, near[static_cast<size_t>(i)]));
    p.far.push_back(false);
  }
  return p;
}

void same_ranking(const stats::RetrievalResult& a, const stats::RetrievalResult& b) {
  REQUIRE(a.nearest == b.nearest);
  REQUIRE(a.distances.size() == b.distances.size());
  for (size_t i = 0; i < a.distances.size(); ++i) CHECK(a.distances[i] == b.distances[i]);  // bit for bit
}

}  // namespace

TEST_CASE("retrieval: the pruned top K is the brute-force ranking, bounds below distances, far shapes skipped",
          "[stats][retrieval][slow]") {
  const Planted p = planted();
  stats::RetrievalOptions o;
  o.k = 2;
  o.brute_force = true;
  const stats::RetrievalResult brute = stats::nearest_shapes(p.query, p.candidates, o);
  o.brute_force = false;
  const stats::RetrievalResult pruned = stats::nearest_shapes(p.query, p.candidates, o);
  CHECK(brute.computed == 6);
  CHECK(brute.skipped == 0);
  same_ranking(pruned, brute);
  for (size_t i = 0; i < p.candidates.size(); ++i) {
    const auto& b = brute.candidates[i];
    INFO("candidate " << i << (p.far[i] ? " (far)" : " (near)") << ": bound " << b.lower_bound << ", chords " << b.chord
                      << " / " << b.reverse_chord << ", distance " << b.distance << ", norm gap " << b.norm_gap);
    CHECK(b.lower_bound <= b.distance);  // the proven bound, on every pair
    CHECK(b.lower_bound == pruned.candidates[i].lower_bound);
    if (pruned.candidates[i].computed) CHECK(pruned.candidates[i].distance == b.distance);
    // the planted configuration: the two nearest are near variants, every far one is skipped
    if (p.far[i]) CHECK_FALSE(pruned.candidates[i].computed);
  }
  for (int i : brute.nearest) CHECK_FALSE(p.far[static_cast<size_t>(i)]);
  CHECK(pruned.skipped >= 3);
  CHECK(pruned.skipped + pruned.computed == 6);
  // the ranking by (distance, index) of every candidate
  std::vector<int> all(6);
  for (int i = 0; i < 6; ++i) all[static_cast<size_t>(i)] = i;
  std::sort(all.begin(), all.end(), [&](int a, int b) {
    return brute.candidates[static_cast<size_t>(a)].distance < brute.candidates[static_cast<size_t>(b)].distance;
  });
  CHECK(std::vector<int>(all.begin(), all.begin() + 2) == brute.nearest);
  // batch 1 and batch 6 skip differently, rank the same
  o.batch = 1;
  same_ranking(stats::nearest_shapes(p.query, p.candidates, o), brute);
  o.batch = 6;
  same_ranking(stats::nearest_shapes(p.query, p.candidates, o), brute);
}

TEST_CASE("retrieval: the staged distance is shape_distance's, bit for bit, both argument orders and modes",
          "[stats][retrieval][slow]") {
  const Planted p = planted();
  const std::vector<PreShape> c = {p.candidates[1], p.candidates[2]};  // a near one and a far one
  for (bool symmetric : {true, false}) {
    stats::RetrievalOptions o;
    o.k = 2;
    o.brute_force = true;
    o.distance.symmetric = symmetric;
    o.query_first = {false, true};
    const stats::RetrievalResult r = stats::nearest_shapes(p.query, c, o);
    shape_space::DistanceOptions d;
    d.symmetric = symmetric;
    d.landmarks = p.standard;
    const auto d0 = shape_space::shape_distance(*p.grid, c[0].surface(), p.query.surface(), d);
    const auto d1 = shape_space::shape_distance(*p.grid, p.query.surface(), c[1].surface(), d);
    INFO("symmetric " << symmetric << ": " << r.candidates[0].distance << " vs " << d0.distance << ", "
                      << r.candidates[1].distance << " vs " << d1.distance);
    CHECK(r.candidates[0].distance == d0.distance);
    CHECK(r.candidates[1].distance == d1.distance);
    CHECK(r.candidates[0].flipped == d0.flipped);
    CHECK(r.candidates[1].flipped == d1.flipped);
    CHECK(r.candidates[0].lower_bound <= d0.distance);
    CHECK(r.candidates[1].lower_bound <= d1.distance);
    if (!symmetric) CHECK(r.candidates[0].reverse_chord == -1);
  }
}

TEST_CASE("retrieval: the same on 1 and 2 threads", "[stats][retrieval][slow]") {
  const Planted p = planted();
  stats::RetrievalOptions o;
  o.k = 2;
  set_adaptive_threads(false);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = stats::nearest_shapes(p.query, p.candidates, o);
  omp_set_num_threads(2);
  const auto two = stats::nearest_shapes(p.query, p.candidates, o);
  omp_set_num_threads(before);
  set_adaptive_threads(true);
  same_ranking(one, two);
  CHECK(one.computed == two.computed);
  for (size_t i = 0; i < p.candidates.size(); ++i) CHECK(one.candidates[i].lower_bound == two.candidates[i].lower_bound);
}

TEST_CASE("retrieval: K beyond the candidates returns them all in order, and bad input is refused", "[stats][retrieval]") {
  auto g = std::make_shared<const sphere::Grid>(16, 32);
  const auto base = synth::creature();
  const Points S = sphere::layout_from_positions(*g, base.landmark_params, base.mirror_pairs);
  synth::CreatureOptions a, b;
  b.tail_bend_deg = 50;
  const PreShape q = landmarked_creature(g, S, {});
  const std::vector<PreShape> c = {landmarked_creature(g, S, b), landmarked_creature(g, S, a)};
  stats::RetrievalOptions o;
  o.k = 5;
  const auto r = stats::nearest_shapes(q, c, o);
  REQUIRE(r.nearest.size() == 2);
  CHECK(r.computed == 2);
  CHECK(r.skipped == 0);
  CHECK(r.nearest[0] == 1);  // the query's own copy: distance 0 (both chords are 0)
  CHECK(r.distances[0] <= r.distances[1]);
  CHECK(r.candidates[1].lower_bound <= r.candidates[1].distance);
  CHECK_THROWS_AS(stats::nearest_shapes(q, {}, o), InvalidArgument);
  o.k = 0;
  CHECK_THROWS_AS(stats::nearest_shapes(q, c, o), InvalidArgument);
  o.k = 1;
  o.batch = 0;
  CHECK_THROWS_AS(stats::nearest_shapes(q, c, o), InvalidArgument);
  o.batch = 1;
  o.query_first = {true};
  CHECK_THROWS_AS(stats::nearest_shapes(q, c, o), InvalidArgument);
  o.query_first.clear();
  const PreShape other = PreShape::normalised(sphere::Grid(12, 24), synth::sample_grid(sphere::Grid(12, 24), base));
  CHECK_THROWS_AS(stats::nearest_shapes(q, {other}, o), InvalidArgument);
}

TEST_CASE("the chord's rounding factor is (1 - g) / (1 + g) with g = m u / (1 - m u), m = 3N + T + 8", "[stats][retrieval]") {
  const double u = std::ldexp(1.0, -53);
  const int N = sphere::Grid().size(), T = 8;
  const double m = 3.0 * N + T + 8, gamma = m * u / (1 - m * u);
  const double f = stats::chord_rounding_factor(N, T);
  CHECK(f < (1 - gamma) / (1 + gamma));  // rounded down
  CHECK(f > (1 - gamma) / (1 + gamma) - 1e-15);
  CHECK(1 - f < 1e-11);  // what it costs the pruning: nothing visible
  CHECK(1 - f > 1e-12);
  CHECK_THROWS_AS(stats::chord_rounding_factor(0, T), InvalidArgument);
}

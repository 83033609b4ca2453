#include "atlas/stats/retrieval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/geodesic/path_straightening.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/surface_source.h"

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#endif

namespace atlas::stats {
namespace {

int retrieval_thread() {
#ifdef ATLAS_WITH_OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

double retrieval_seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One candidate pair as shape_space::shape_distance sees it: f1 = a, f2 = b; the registrations
// of stage 1 (b onto a; a onto b in the symmetric mode), finished by shape_space::finish_distance.
struct RetrievalPair {
  const Points* a = nullptr;
  const Points* b = nullptr;
  registration::RegistrationResult forward, backward;  // b onto a, a onto b
};

}  // namespace

double chord_rounding_factor(int grid_size, int steps) {
  ATLAS_REQUIRE(grid_size >= 1 && steps >= 1, "chord_rounding_factor: grid size and steps must be >= 1");
  const double u = std::ldexp(1.0, -53);  // unit round-off of IEEE double, round to nearest
  const double m = 3.0 * grid_size + steps + 8;
  ATLAS_REQUIRE(m * u < 0.5, "chord_rounding_factor: grid too large for the rounding bound");
  const double gamma = m * u / (1 - m * u);
  // rounded down: (1 - g) and (1 + g) are exact to u, so shave a few more ulps off the quotient
  return (1 - gamma) / (1 + gamma) * (1 - 4 * u);
}

RetrievalResult nearest_shapes(const shape_space::PreShape& query, const std::vector<shape_space::PreShape>& candidates,
                               const RetrievalOptions& opts, const std::function<void(const RetrievalProgress&)>& progress) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const int n = static_cast<int>(candidates.size());
  ATLAS_REQUIRE(n >= 1, "nearest_shapes: no candidates");
  ATLAS_REQUIRE(opts.k >= 1, "nearest_shapes: k must be >= 1");
  ATLAS_REQUIRE(opts.batch >= 1, "nearest_shapes: batch must be >= 1");
  ATLAS_REQUIRE(opts.query_first.empty() || static_cast<int>(opts.query_first.size()) == n,
                "nearest_shapes: query_first needs one entry per candidate");
  ATLAS_REQUIRE(!opts.distance.path.levels.empty(), "nearest_shapes: the path options have no levels");
  const sphere::Grid& g = query.grid();
  for (const auto& c : candidates) {
    ATLAS_REQUIRE(c.grid().size() == g.size() && c.grid().n_theta() == g.n_theta(),
                  "nearest_shapes: the candidates must be on the query's grid");
    ATLAS_REQUIRE(c.landmarks().rows() == query.landmarks().rows(),
                  "nearest_shapes: the candidates must have the query's number of landmarks");
  }
  shape_space::DistanceOptions o = opts.distance;
  o.landmarks = query.landmarks();
  const int k = std::min(opts.k, n);

  RetrievalResult out;
  out.candidates.resize(static_cast<size_t>(n));
  std::vector<RetrievalPair> pairs(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const bool qf = !opts.query_first.empty() && opts.query_first[static_cast<size_t>(i)];
    RetrievalPair& p = pairs[static_cast<size_t>(i)];
    p.a = qf ? &query.surface() : &candidates[static_cast<size_t>(i)].surface();
    p.b = qf ? &candidates[static_cast<size_t>(i)].surface() : &query.surface();
    out.candidates[static_cast<size_t>(i)].norm_gap =
        std::abs(sphere::norm(g, query.q()) - sphere::norm(g, candidates[static_cast<size_t>(i)].q()));
  }

  // stage 1: the registrations, one (candidate, direction) per thread
  const int directions = o.symmetric ? 2 : 1;
  const int tasks = n * directions;
  std::vector<std::exception_ptr> errors(static_cast<size_t>(tasks));
  std::vector<double> task_seconds(static_cast<size_t>(tasks), 0.0);
  int registered_tasks = 0;
  ThreadBudget budget;
  const int threads = budget.threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1 && tasks > 1)
  for (int t = 0; t < tasks; ++t) {
    const auto ts = clock::now();
    try {
      RetrievalPair& p = pairs[static_cast<size_t>(t / directions)];
      const bool back = t % directions == 1;
      (back ? p.backward : p.forward) = shape_space::register_for_distance(g, back ? *p.b : *p.a, back ? *p.a : *p.b, o);
    } catch (...) {
      errors[static_cast<size_t>(t)] = std::current_exception();
    }
    task_seconds[static_cast<size_t>(t)] = retrieval_seconds(ts);
#pragma omp critical(retrieval_progress)
    {
      ++registered_tasks;
      if (progress && retrieval_thread() == 0) progress({registered_tasks / directions, n, 0});
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);

  // the lower bounds: the chords after registration, less the rounding slack
  const double factor = chord_rounding_factor(g.size(), o.path.levels.back().steps);
  for (int i = 0; i < n; ++i) {
    RetrievalCandidate& c = out.candidates[static_cast<size_t>(i)];
    const RetrievalPair& p = pairs[static_cast<size_t>(i)];
    // between the ends the path joins (normalised again in the pre-shape space)
    c.chord = geodesic::chord(g, *p.a, p.forward.registered, o.path);
    double lowest = c.chord;
    if (o.symmetric) {
      c.reverse_chord = geodesic::chord(g, *p.b, p.backward.registered, o.path);
      lowest = std::min(lowest, c.reverse_chord);
    }
    c.lower_bound = lowest * factor;
    c.registration_seconds = task_seconds[static_cast<size_t>(i * directions)] +
                             (o.symmetric ? task_seconds[static_cast<size_t>(i * directions + 1)] : 0.0);
  }
  out.registration_seconds = retrieval_seconds(t0);
  if (progress) progress({n, n, 0});

  // stage 2: geodesics in order of (bound, index), until the next bound exceeds the K-th distance
  const auto t1 = clock::now();
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  auto bound = [&](int i) { return out.candidates[static_cast<size_t>(i)].lower_bound; };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return bound(a) < bound(b) || (bound(a) == bound(b) && a < b); });
  auto by_distance = [&](int a, int b) {
    const double da = out.candidates[static_cast<size_t>(a)].distance, db = out.candidates[static_cast<size_t>(b)].distance;
    return da < db || (da == db && a < b);
  };
  std::vector<int> done;  // computed candidates
  auto kth_distance = [&]() {
    if (static_cast<int>(done.size()) < k) return std::numeric_limits<double>::infinity();
    std::vector<int> s = done;
    std::nth_element(s.begin(), s.begin() + (k - 1), s.end(), by_distance);
    return out.candidates[static_cast<size_t>(s[static_cast<size_t>(k - 1)])].distance;
  };
  size_t next = 0;
  while (next < order.size()) {
    const int have = static_cast<int>(done.size());
    const size_t want = opts.brute_force ? order.size() : static_cast<size_t>(have < k ? k - have : opts.batch);
    const double dk = kth_distance();
    std::vector<int> round;
    // a bound above the K-th distance: that candidate and all after it (larger bounds) are out
    while (round.size() < want && next < order.size() && (opts.brute_force || !(bound(order[next]) > dk)))
      round.push_back(order[next++]);
    if (round.empty()) break;
    const int r = static_cast<int>(round.size());
    std::vector<std::exception_ptr> errs(round.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1 && r > 1)
    for (int j = 0; j < r; ++j) {
      const auto ts = clock::now();
      const int i = round[static_cast<size_t>(j)];
      RetrievalCandidate& c = out.candidates[static_cast<size_t>(i)];
      try {
        RetrievalPair& p = pairs[static_cast<size_t>(i)];
        const shape_space::DistanceResult d = shape_space::finish_distance(g, *p.a, *p.b, std::move(p.forward), std::move(p.backward), o);
        c.distance = d.distance;
        c.flipped = d.flipped;
        if (!std::isfinite(c.distance))
          throw NumericalError("nearest_shapes: candidate " + std::to_string(i) + ": non-finite geodesic length");
        c.computed = true;
      } catch (...) {
        errs[static_cast<size_t>(j)] = std::current_exception();
      }
      c.geodesic_seconds = retrieval_seconds(ts);
    }
    for (const auto& e : errs)
      if (e) std::rethrow_exception(e);
    done.insert(done.end(), round.begin(), round.end());
    if (progress) progress({n, n, static_cast<int>(done.size())});
  }
  std::sort(done.begin(), done.end(), by_distance);
  for (int j = 0; j < k; ++j) {
    out.nearest.push_back(done[static_cast<size_t>(j)]);
    out.distances.push_back(out.candidates[static_cast<size_t>(done[static_cast<size_t>(j)])].distance);
  }
  out.computed = static_cast<int>(done.size());
  out.skipped = n - out.computed;
  out.geodesic_seconds = retrieval_seconds(t1);
  out.seconds = retrieval_seconds(t0);
  return out;
}

}  // namespace atlas::stats

// Landmark matching by Mobius voting (see mobius_voting.h).
#include "atlas/landmarks/mobius_voting.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <random>
#include <set>
#include <string>

#include "atlas/core/error.h"
#include "atlas/landmarks/hks.h"

namespace atlas::landmarks {
namespace {

using C = std::complex<double>;
struct Homog {  // a point of the Riemann sphere as a pair (p, q), z = p / q
  C p, q;
};
struct Mobius {  // z -> (a z + b) / (c z + d)
  C a, b, c, d;
  Homog operator()(const Homog& z) const { return {a * z.p + b * z.q, c * z.p + d * z.q}; }
  Mobius then(const Mobius& m) const {  // m after this
    return {m.a * a + m.b * c, m.a * b + m.b * d, m.c * a + m.d * c, m.c * b + m.d * d};
  }
  Mobius inverse() const { return {d, -b, -c, a}; }  // up to the determinant, which cancels
};

// stereographic projection from the north pole, in homogeneous form (finite everywhere)
Homog stereo(const Eigen::RowVector3d& s) {
  if (s.z() > 0) return {C(1 + s.z(), 0), C(s.x(), -s.y())};
  return {C(s.x(), s.y()), C(1 - s.z(), 0)};
}
Eigen::Vector3d unstereo(const Homog& h) {
  const double n = std::norm(h.p) + std::norm(h.q);
  const C pq = h.p * std::conj(h.q);
  return Eigen::Vector3d(2 * pq.real(), 2 * pq.imag(), std::norm(h.p) - std::norm(h.q)) / n;
}
// the map sending z1, z2, z3 (distinct) to 0, 1, infinity: z -> (z - z1)(z2 - z3) / ((z - z3)(z2 - z1))
Mobius to_01inf(const Homog& z1, const Homog& z2, const Homog& z3) {
  // in homogeneous form, (z - zk) ~ q_k p - p_k q, and zi - zj ~ p_i q_j - p_j q_i
  const C k23 = z2.p * z3.q - z3.p * z2.q, k21 = z2.p * z1.q - z1.p * z2.q;
  return {z1.q * k23, -z1.p * k23, z3.q * k21, -z3.p * k21};
}

// the map sending the triplet to the cube roots of unity
Mobius canonical(const Homog& z1, const Homog& z2, const Homog& z3) {
  constexpr double kPi = 3.14159265358979323846;
  static const C w1(1, 0), w2 = std::polar(1.0, 2 * kPi / 3), w3 = std::polar(1.0, -2 * kPi / 3);
  static const Mobius s = to_01inf({w1, 1}, {w2, 1}, {w3, 1});
  return to_01inf(z1, z2, z3).then(s.inverse());
}

}  // namespace

Eigen::MatrixXd hks_descriptor(const mesh::LaplaceSpectrum& s, const std::vector<double>& times) {
  ATLAS_REQUIRE(!times.empty(), "hks_descriptor: no times");
  Eigen::MatrixXd d(s.vectors.rows(), static_cast<Eigen::Index>(times.size()));
  for (size_t j = 0; j < times.size(); ++j) {
    const Eigen::VectorXd h = heat_kernel_signature(s, times[j]);
    Eigen::ArrayXd l = h.array().max(1e-300).log();
    d.col(static_cast<Eigen::Index>(j)) = (l - l.mean()).matrix();
  }
  return d;
}

MatchResult match_landmarks(const MatchShape& a, const std::vector<int>& al, const MatchShape& b, const std::vector<int>& pool,
                            const MatchOptions& o, const std::vector<int>& a_extra, const MatchDistances* geo) {
  const int n = static_cast<int>(al.size());
  ATLAS_REQUIRE(n >= 3, "match_landmarks: at least 3 landmarks on A");
  ATLAS_REQUIRE(pool.size() >= 3, "match_landmarks: at least 3 candidate vertices on B");
  ATLAS_REQUIRE(a.sphere.rows() == a.signature.rows() && b.sphere.rows() == b.signature.rows() &&
                    a.signature.cols() == b.signature.cols(),
                "match_landmarks: the spheres and signatures of A and B disagree in size");
  ATLAS_REQUIRE(o.candidates >= 1 && o.votes >= 1 && o.configurations >= 1 && o.beam >= 1, "match_landmarks: bad options");
  for (int v : al) ATLAS_REQUIRE(v >= 0 && v < a.sphere.rows(), "match_landmarks: landmark vertex out of range");
  for (int v : a_extra) ATLAS_REQUIRE(v >= 0 && v < a.sphere.rows(), "match_landmarks: sample vertex out of range");
  for (int v : pool) ATLAS_REQUIRE(v >= 0 && v < b.sphere.rows(), "match_landmarks: pool vertex out of range");
  const int np = static_cast<int>(pool.size());
  if (geo)
    ATLAS_REQUIRE(geo->a.rows() == n && geo->a.cols() == n && geo->b.rows() == np && geo->b.cols() == np,
                  "match_landmarks: the geodesic distance matrices must be n x n and pool x pool");
  MatchResult out;
  // 1. candidates by signature
  const int k = std::min(o.candidates, np);
  std::vector<std::vector<int>> cand(static_cast<size_t>(n));  // indices into pool
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < np; ++j)
      d.emplace_back((a.signature.row(al[static_cast<size_t>(i)]) - b.signature.row(pool[static_cast<size_t>(j)])).squaredNorm(), j);
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    for (int j = 0; j < k; ++j) cand[static_cast<size_t>(i)].push_back(d[static_cast<size_t>(j)].second);
  }
  // 2. voting. A's samples: its landmarks (first), then the extra samples; the deformation error
  // of a triplet's maps is the mean distance of the mutually nearest sample pairs other than the
  // triplet's own three (which the maps send onto each other exactly)
  std::vector<int> as = al;
  for (int v : a_extra)
    if (std::find(al.begin(), al.end(), v) == al.end()) as.push_back(v);
  const int na = static_cast<int>(as.size());
  std::vector<Homog> za, zb;
  for (int v : as) za.push_back(stereo(a.sphere.row(v)));
  for (int v : pool) zb.push_back(stereo(b.sphere.row(v)));
  Eigen::MatrixXd votes = Eigen::MatrixXd::Zero(n, np);
  std::mt19937_64 rng(o.seed);
  auto pick = [&](int m) { return static_cast<int>(rng() % static_cast<std::uint64_t>(m)); };
  Eigen::Matrix<double, Eigen::Dynamic, 3> ma(na, 3), mb(np, 3);
  const int need = std::max(1, (na - 3) / 3);  // mutual pairs besides the triplet, for a vote
  for (int it = 0; it < o.votes; ++it) {
    const int i1 = pick(n), i2 = pick(n), i3 = pick(n);
    if (i1 == i2 || i2 == i3 || i1 == i3) continue;
    const int c1 = cand[static_cast<size_t>(i1)][static_cast<size_t>(pick(k))],
              c2 = cand[static_cast<size_t>(i2)][static_cast<size_t>(pick(k))],
              c3 = cand[static_cast<size_t>(i3)][static_cast<size_t>(pick(k))];
    if (c1 == c2 || c2 == c3 || c1 == c3) continue;
    const Mobius mA = canonical(za[static_cast<size_t>(i1)], za[static_cast<size_t>(i2)], za[static_cast<size_t>(i3)]);
    const Mobius mB = canonical(zb[static_cast<size_t>(c1)], zb[static_cast<size_t>(c2)], zb[static_cast<size_t>(c3)]);
    for (int i = 0; i < na; ++i) ma.row(i) = unstereo(mA(za[static_cast<size_t>(i)])).transpose();
    for (int j = 0; j < np; ++j) mb.row(j) = unstereo(mB(zb[static_cast<size_t>(j)])).transpose();
    if (na == n) {
      // landmarks only: each landmark outside the triplet takes its nearest own candidate; the
      // error is their mean distance; the triplet's landmarks vote for their triplet partners
      double sum = 0;
      std::vector<int> best(static_cast<size_t>(n));
      for (int i = 0; i < n; ++i) {
        if (i == i1 || i == i2 || i == i3) {
          best[static_cast<size_t>(i)] = i == i1 ? c1 : i == i2 ? c2 : c3;
          continue;
        }
        double bd = std::numeric_limits<double>::infinity();
        for (int j : cand[static_cast<size_t>(i)]) {
          const double d = (ma.row(i) - mb.row(j)).norm();
          if (d < bd) bd = d, best[static_cast<size_t>(i)] = j;
        }
        sum += bd;
      }
      const double vote = 1.0 / (o.eps + sum / std::max(1, n - 3));
      std::vector<int> used(best);
      std::sort(used.begin(), used.end());
      if (std::adjacent_find(used.begin(), used.end()) != used.end()) continue;  // two landmarks on one point
      for (int i = 0; i < n; ++i) votes(i, best[static_cast<size_t>(i)]) += vote;
      continue;
    }
    // squared chordal distances, then mutually nearest pairs
    const Eigen::MatrixXd D = (ma.rowwise().squaredNorm() * Eigen::RowVectorXd::Ones(np) +
                               Eigen::VectorXd::Ones(na) * mb.rowwise().squaredNorm().transpose() - 2 * ma * mb.transpose())
                                  .cwiseMax(0.0);
    Eigen::VectorXi row_best(na), col_best(np);
    for (int i = 0; i < na; ++i) D.row(i).minCoeff(&row_best[i]);
    for (int j = 0; j < np; ++j) D.col(j).minCoeff(&col_best[j]);
    int pairs = 0;
    double sum = 0;
    for (int i = 0; i < na; ++i)
      if (col_best[row_best[i]] == i && i != i1 && i != i2 && i != i3) ++pairs, sum += std::sqrt(D(i, row_best[i]));
    if (pairs < need) continue;
    const double vote = 1.0 / (o.eps + sum / pairs);
    for (int i = 0; i < n; ++i)
      if (col_best[row_best[i]] == i) votes(i, row_best[i]) += vote;
  }
  // 3. configurations: each landmark among its best-voted pool points (its signature candidates
  // when fewer were voted for), distinct; every such assignment when there are at most 50,000,
  // else a beam search on the sums of votes keeps the `beam` best
  std::vector<std::vector<int>> keep(static_cast<size_t>(n));
  double combos = 1;
  for (int i = 0; i < n; ++i) {
    std::vector<int> opts(static_cast<size_t>(np));
    std::iota(opts.begin(), opts.end(), 0);
    std::stable_sort(opts.begin(), opts.end(), [&](int x, int y) { return votes(i, x) > votes(i, y); });
    auto& kp = keep[static_cast<size_t>(i)];
    for (int j : opts)
      if (votes(i, j) > 0 && static_cast<int>(kp.size()) < k) kp.push_back(j);
    for (int j : cand[static_cast<size_t>(i)])
      if (static_cast<int>(kp.size()) < k && std::find(kp.begin(), kp.end(), j) == kp.end()) kp.push_back(j);
    combos *= static_cast<double>(kp.size());
  }
  const size_t width = combos <= 50000 ? static_cast<size_t>(combos) + 1 : static_cast<size_t>(o.beam);
  struct Partial {
    double score;
    std::vector<int> js;
  };
  std::vector<Partial> beam{{0.0, {}}};
  for (int i = 0; i < n; ++i) {
    std::vector<Partial> next;
    for (const auto& p : beam)
      for (int j : keep[static_cast<size_t>(i)]) {
        if (std::find(p.js.begin(), p.js.end(), j) != p.js.end()) continue;
        Partial q = p;
        q.score += votes(i, j);
        q.js.push_back(j);
        next.push_back(std::move(q));
      }
    std::stable_sort(next.begin(), next.end(), [](const Partial& x, const Partial& y) { return x.score > y.score; });
    if (next.size() > width) next.resize(width);
    beam = std::move(next);
    if (beam.empty()) break;  // fewer distinct candidates than landmarks
  }
  // ranked by their own consistency: for every triplet of landmarks, the Mobius maps of the
  // triplet and its partners, and the mean chordal misfit of the other landmarks (averaged over
  // the triplets); with geodesic distances, plus the mean relative change of the landmarks'
  // pairwise distances (near-isometric shapes keep them; a left-right swap of a symmetric shape
  // keeps them too, and only the orientation-preserving Mobius maps tell it apart)
  struct Ranked {
    double error, votes;
    std::vector<int> js;
  };
  std::vector<Ranked> ranked;
  for (const auto& p : beam) {
    if (static_cast<int>(p.js.size()) != n) continue;
    double total = 0;
    int count = 0;
    for (int i1 = 0; i1 < n; ++i1)
      for (int i2 = i1 + 1; i2 < n; ++i2)
        for (int i3 = i2 + 1; i3 < n; ++i3) {
          const auto zb_of = [&](int i) { return zb[static_cast<size_t>(p.js[static_cast<size_t>(i)])]; };
          const Mobius mA = canonical(za[static_cast<size_t>(i1)], za[static_cast<size_t>(i2)], za[static_cast<size_t>(i3)]);
          const Mobius mB = canonical(zb_of(i1), zb_of(i2), zb_of(i3));
          double sum = 0;
          for (int i = 0; i < n; ++i)
            if (i != i1 && i != i2 && i != i3) sum += (unstereo(mA(za[static_cast<size_t>(i)])) - unstereo(mB(zb_of(i)))).norm();
          total += n > 3 ? sum / (n - 3) : 0;
          ++count;
        }
    double error = total / count;
    if (geo) {
      double d = 0;
      int m = 0;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j, ++m) {
          const double da = geo->a(i, j), db = geo->b(p.js[static_cast<size_t>(i)], p.js[static_cast<size_t>(j)]);
          d += std::abs(da - db) / std::max(0.5 * (da + db), 1e-12);
        }
      error = d / std::max(m, 1) + o.mobius_weight * error;
    }
    ranked.push_back({error, p.score, p.js});
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const Ranked& x, const Ranked& y) {
    return x.error < y.error || (x.error == y.error && x.votes > y.votes);
  });
  for (const auto& p : ranked) {
    if (static_cast<int>(out.configurations.size()) >= o.configurations) break;
    MatchConfiguration c;
    for (int j : p.js) c.vertices.push_back(pool[static_cast<size_t>(j)]);
    c.score = p.votes;
    c.error = p.error;
    c.cost = p.error;
    out.configurations.push_back(std::move(c));
  }
  for (int i = 0; i < n; ++i) {
    std::vector<int> v;
    for (int j : cand[static_cast<size_t>(i)]) v.push_back(pool[static_cast<size_t>(j)]);
    out.candidates.push_back(std::move(v));
  }
  return out;
}

}  // namespace atlas::landmarks

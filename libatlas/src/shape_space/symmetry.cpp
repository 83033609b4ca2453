#include "atlas/shape_space/symmetry.h"

#include <algorithm>
#include <chrono>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/sphere_map.h"

namespace atlas::shape_space {

Eigen::Matrix3d reflection() { return Eigen::Vector3d(1, -1, 1).asDiagonal(); }

PreShape mirror_image(const PreShape& f, const MirrorPairs& pairs, bool* resampled) {
  const sphere::Grid& grid = f.grid();
  const Points& s = f.landmarks();
  const int n = static_cast<int>(s.rows());
  const std::vector<int> pi = mirror_permutation(n, pairs);
  const Eigen::Matrix3d R = reflection();
  // g = R f o sigma on the grid: sigma maps node (i, j) to node (i, (n_phi - j) mod n_phi)
  const Points& F = f.surface();
  Points g(F.rows(), 3);
  const int np = grid.n_phi();
  for (int i = 0; i < grid.n_theta(); ++i)
    for (int j = 0; j < np; ++j)
      g.row(grid.index(i, j)) = (R * F.row(grid.index(i, (np - j) % np)).transpose()).transpose();
  const bool symmetric = is_mirror_symmetric(s, pairs);
  if (resampled) *resampled = !symmetric;
  if (symmetric) return PreShape::normalised(f.shared_grid(), g, s);  // normalised only against round-off
  // landmark j of g is at sigma(s_pi(j)): warp it onto s_j
  Points dirs(n, 3);
  for (int j = 0; j < n; ++j) dirs.row(j) = sphere::mirror(Vec3(s.row(pi[static_cast<size_t>(j)]).transpose())).transpose();
  return warp_to_layout(f.shared_grid(), g, dirs, s);
}

PreShape path_midpoint(std::shared_ptr<const sphere::Grid> grid, const geodesic::PathResult& path, const Points& landmarks) {
  ATLAS_REQUIRE(!path.path.empty(), "path_midpoint: empty path");
  const size_t T = path.path.size() - 1;
  if (T == 0) return PreShape::normalised(std::move(grid), path.path[0], landmarks);
  // the arc-length midpoint: the straightened path is not exactly constant-speed, so F_{T/2} may
  // lie off the middle; interpolate linearly within the segment that holds half the length
  std::vector<double> seg(T);
  double total = 0;
  for (size_t k = 0; k < T; ++k) {
    double e = 0, l = 0;
    geodesic::path_energy(*grid, {path.path[k], path.path[k + 1]}, e, l);
    seg[k] = l;
    total += l;
  }
  double run = 0;
  for (size_t k = 0; k < T; ++k) {
    if (run + seg[k] >= total / 2 || k + 1 == T) {
      const double t = seg[k] > 0 ? std::clamp((total / 2 - run) / seg[k], 0.0, 1.0) : 0.0;
      return PreShape::normalised(std::move(grid), Points((1 - t) * path.path[k] + t * path.path[k + 1]), landmarks);
    }
    run += seg[k];
  }
  return PreShape::normalised(std::move(grid), path.path[T / 2], landmarks);
}

namespace {

// One symmetrising step of the parameterisation: with gamma (G on the grid) registering the mirror
// image g = R f o sigma onto f, psi(s) is the midpoint on S^2 of s and sigma(G(sigma(s))) (about
// gamma^-1/2), taken t of the way (t = 1/2: the midpoint), and the composite map becomes Psi o psi
// (Psi interpolated bilinearly, renormalised, the landmark nodes held). sigma maps node (i, j) to
// node (i, (n_phi - j) mod n_phi).
Points symmetrising_step(const sphere::Grid& grid, const Points& Psi, const Points& G, const std::vector<int>& landmark_nodes,
                         double t) {
  const int np = grid.n_phi();
  const Points& S = grid.points();
  Points psi(S.rows(), 3);
  for (int i = 0; i < grid.n_theta(); ++i)
    for (int j = 0; j < np; ++j) {
      const Vec3 s = S.row(grid.index(i, j)).transpose();
      const Vec3 h = sphere::mirror(Vec3(G.row(grid.index(i, (np - j) % np)).transpose()));
      psi.row(grid.index(i, j)) = (s + t * (h - s)).normalized().transpose();
    }
  Points P = sphere::interpolate(grid, Psi, psi);
  P.rowwise().normalize();
  for (int k : landmark_nodes) P.row(k) = Psi.row(k);
  return P;
}

}  // namespace

SymmetryResult symmetry_score(const PreShape& f, const MirrorPairs& pairs, const SymmetryOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  ATLAS_REQUIRE(opts.symmetrise_rounds >= 0 && opts.symmetrise_rounds <= SymmetryOptions::kMaxRounds,
                "symmetry: symmetrise_rounds must be 0 to " + std::to_string(SymmetryOptions::kMaxRounds) + " (got " +
                    std::to_string(opts.symmetrise_rounds) + "; each round is one registration, and 2 suffice on the shapes measured)");
  SymmetryResult r;
  const sphere::Grid& grid = f.grid();
  DistanceOptions o = opts.distance;
  o.landmarks = f.landmarks();
  // round 0: f itself; round k: f o Psi_k. The round with the lowest registration energy is scored.
  PreShape fk = f;
  PreShape g = mirror_image(fk, pairs, &r.resampled);
  registration::RegistrationResult reg = register_for_distance(grid, fk.surface(), g.surface(), o);
  Points Psi = grid.points();
  r.round_energies.push_back(reg.final_energy);
  PreShape best_f = fk, best_g = g;
  registration::RegistrationResult best = reg;
  Points best_Psi = Psi;
  const int rounds = r.resampled ? 0 : opts.symmetrise_rounds;
  // a step that would fold Psi (or squeeze it below the registration's own floor) is halved once,
  // then the rounds stop
  const double floor = std::max(o.registration.min_jacobian, 1e-3);
  for (int k = 1; k <= rounds; ++k) {
    Points next;
    for (double t : {0.5, 0.25}) {
      next = symmetrising_step(grid, Psi, reg.gamma, fk.landmark_nodes(), t);
      if (sphere::min_jacobian(grid, next) >= floor) break;
      next.resize(0, 3);
    }
    if (next.rows() == 0) break;
    try {
      PreShape nf = PreShape::normalised(f.shared_grid(), f.source().evaluate(next), f.landmarks());
      PreShape ng = mirror_image(nf, pairs);
      reg = register_for_distance(grid, nf.surface(), ng.surface(), o);
      Psi = std::move(next);
      fk = std::move(nf);
      g = std::move(ng);
    } catch (const NumericalError&) {
      break;  // a round that fails numerically ends the rounds; the best round so far is scored
    }
    r.rounds = k;
    r.round_energies.push_back(reg.final_energy);
    if (reg.final_energy < best.final_energy) {
      best_f = fk;
      best_g = g;
      best = reg;
      best_Psi = Psi;
      r.scored_round = k;
    }
  }
  registration::RegistrationResult backward;
  if (o.symmetric) backward = register_for_distance(grid, best_g.surface(), best_f.surface(), o);
  r.distance = finish_distance(grid, best_f.surface(), best_g.surface(), std::move(best), std::move(backward), o);
  r.asymmetry = r.distance.distance;
  r.chord = r.distance.path.chord;
  r.mirror = best_g.surface();
  r.parameterisation = std::move(best_Psi);
  r.symmetrised = path_midpoint(f.shared_grid(), r.distance.path, f.landmarks()).surface();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace atlas::shape_space

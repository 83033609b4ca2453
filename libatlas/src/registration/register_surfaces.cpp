#include "atlas/registration/register_surfaces.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "atlas/basis/tangent_basis.h"
#include "atlas/basis/tangent_transform.h"
#include "atlas/core/allocator.h"
#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/qmap/q_derivative.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/constrained_basis.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/s2.h"
#include "atlas/sphere/sphere_map.h"
#include "floor_slide.h"

namespace atlas::registration {

const char* to_string(RegistrationStatus s) {
  switch (s) {
    case RegistrationStatus::Converged: return "converged";
    case RegistrationStatus::Cancelled: return "cancelled";
    default: return "max_iterations";
  }
}

RegistrationOptions minimising_options() {
  RegistrationOptions o;
  o.slide_on_floor = true;
  return o;
}

double rigid_energy(const sphere::Grid& g, const Points& f1, const Points& f2) {
  ATLAS_REQUIRE(f1.rows() == g.size() && f2.rows() == g.size(), "rigid_energy: surfaces do not match the grid");
  const Points q1 = qmap::q_map(g, f1), q2 = qmap::q_map(g, f2);
  const Points d = q1 - qmap::rotate(qmap::optimal_rotation(g, q1, q2), q2);
  return sphere::inner(g, d, d);
}

namespace {

// The floor's slide (RegistrationOptions::slide_on_floor): the cells within this factor of the
// floor are kept from shrinking, at most this many of them (the smallest)
constexpr double kSlideBand = 1.5;
constexpr int kSlideCells = 16;

// One level: a grid, its q1, the transform and the constrained projector.
struct Level {
  sphere::Grid grid;
  Points q1;
  std::unique_ptr<basis::TangentTransform> T;
  Eigen::MatrixXd projector;  // empty = unconstrained
  std::vector<int> lm_nodes;
  int degree = 0;
  int fields = 0;  // constrained fields (with landmarks)
  const FeatureTerm* features = nullptr;  // active feature term, or null
  Eigen::MatrixXd h1;                     // its target on this level's grid (#N x C)
};

struct Eval {
  Points f;   // f2 o G
  Points q;   // q(f2 o G), unrotated
  Eigen::MatrixXd h;  // the features h2 o G (#N x C, with a feature term)
  double Eh = 0;  // the feature term's energy (independent of O)
  double E = 0;   // the whole objective: ||q1 - O q||^2 + Eh
};

// w sum_c || h1_c - h_c ||^2 on a grid (ring by ring, in a fixed order)
double feature_energy(const sphere::Grid& g, double w, const Eigen::MatrixXd& h1, const Eigen::MatrixXd& h) {
  double total = 0.0;
  const int np = g.n_phi();
  for (int i = 0; i < g.n_theta(); ++i) total += g.ring_weight(i) * (h1.middleRows(i * np, np) - h.middleRows(i * np, np)).squaredNorm();
  return w * total;
}

// the feature term at G (E_h and the sampled features)
void evaluate_features(const Level& lv, const Points& G, Eval& e) {
  e.Eh = 0;
  if (!lv.features) return;
  e.h = lv.features->source->evaluate(G);
  e.Eh = feature_energy(lv.grid, lv.features->weight, lv.h1, e.h);
}

// the q-map part of the energy for rotation O
double q_energy(const Level& lv, const Eval& e, const Rotation& O) {
  const Points d = lv.q1 - qmap::rotate(O, e.q);
  return sphere::inner(lv.grid, d, d);
}

Eval evaluate(const Level& lv, const sphere::SurfaceSource& src, const Points& G, const Rotation& O) {
  Eval e;
  e.f = src.evaluate(G);
  e.q = qmap::q_map(lv.grid, e.f);
  evaluate_features(lv, G, e);
  e.E = q_energy(lv, e, O) + e.Eh;
  return e;
}

// adds the feature term's c_i = w sum_c <h1_c - h~_c, Dh~_c[b_i]> to the frame components (ut, up)
// of the field analysed into the gradient; Dh~ is the central-difference Jacobian of h~ = h2 o G on
// the grid, as Df~ is for the q-map part
void add_feature_gradient(const Level& lv, const Eval& e, Eigen::VectorXd& ut, Eigen::VectorXd& up) {
  if (!lv.features) return;
  const sphere::Grid& g = lv.grid;
  const double w = lv.features->weight;
  for (Eigen::Index c = 0; c < e.h.cols(); ++c) {
    const Eigen::VectorXd hc = e.h.col(c);
    const Eigen::VectorXd r = lv.h1.col(c) - hc;
    const Eigen::VectorXd ht = sphere::diff_theta(g, hc), hp = sphere::diff_phi(g, hc);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g.n_theta(); ++i) {
      const double inv_s = 1.0 / g.sin_theta()[i];
      for (int j = 0; j < g.n_phi(); ++j) {
        const int k = g.index(i, j);
        ut[k] += w * r[k] * ht[k];
        up[k] += w * r[k] * hp[k] * inv_s;
      }
    }
  }
}

// Gradient coefficients c (full basis of degree L) at the current evaluation: c_i is minus half
// the derivative of E along G o exp(eps b_i).
//  Discrete:   c_i = <dQ^*[O^T r], Df~[b_i]>, the exact discrete linearisation of Q composed with
//              the central-difference Jacobian of f~ = f2 o G (consistent with the discrete E).
//  Continuum:  c_i = <g, b_i> + int h div b_i, g = sum_d r_d grad q~_d, h = r.q~ / 2
//              (docs/registration.md, "Gradient"); equal in the limit, but on under-resolved thin parts it
//              differs from the discrete derivative by tens of percent.
Eigen::VectorXd gradient_coeffs(const Level& lv, const Eval& e, const Rotation& O, GradientForm form) {
  const sphere::Grid& g = lv.grid;
  const Points qr = qmap::rotate(O, e.q);
  const Points r = lv.q1 - qr;
  Eigen::VectorXd ut(g.size()), up(g.size());
  if (form == GradientForm::Discrete) {
    const qmap::QDerivative dq(g, e.f);
    const Points adj = dq.adjoint(qmap::rotate(O.transpose(), r));
    const Points &ft = dq.f_theta(), &fp = dq.f_phi();
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g.n_theta(); ++i) {
      const double inv_s = 1.0 / g.sin_theta()[i];
      for (int j = 0; j < g.n_phi(); ++j) {
        const int k = g.index(i, j);
        ut[k] = adj.row(k).dot(ft.row(k));
        up[k] = adj.row(k).dot(fp.row(k)) * inv_s;
      }
    }
    add_feature_gradient(lv, e, ut, up);
    return lv.T->analyse(ut, up, nullptr, lv.degree);
  }
  const Points qt = sphere::diff_theta(g, qr), qp = sphere::diff_phi(g, qr);
  Eigen::VectorXd h(g.size());
  for (int i = 0; i < g.n_theta(); ++i) {
    const double inv_s = 1.0 / g.sin_theta()[i];
    for (int j = 0; j < g.n_phi(); ++j) {
      const int k = g.index(i, j);
      ut[k] = qt.row(k).dot(r.row(k));
      up[k] = qp.row(k).dot(r.row(k)) * inv_s;
      h[k] = 0.5 * r.row(k).dot(qr.row(k));
    }
  }
  add_feature_gradient(lv, e, ut, up);
  return lv.T->analyse(ut, up, &h, lv.degree);
}

Points synthesise(const Level& lv, const Eigen::VectorXd& a) {
  Eigen::VectorXd vt, vp;
  lv.T->synthesise(a, lv.degree, vt, vp);
  const sphere::Grid& g = lv.grid;
  Points v(g.size(), 3);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.size(); ++k) v.row(k) = vt[k] * g.e_theta().row(k) + vp[k] * g.e_phi().row(k);
  for (int k : lv.lm_nodes) v.row(k).setZero();
  return v;
}

// f on a level's grid: plain subsampling on a nested coarse grid, else bilinear interpolation
Points subsample(const sphere::Grid& fine, const sphere::Grid& coarse, const Points& f) {
  return sphere::transfer(fine, coarse, f);
}

// the columns of a #N x C field onto a level's grid, three at a time through transfer()
Eigen::MatrixXd transfer_columns(const sphere::Grid& fine, const sphere::Grid& coarse, const Eigen::MatrixXd& h) {
  Eigen::MatrixXd out(coarse.size(), h.cols());
  for (Eigen::Index c = 0; c < h.cols(); c += 3) {
    Points block = Points::Zero(fine.size(), 3);
    const Eigen::Index n = std::min<Eigen::Index>(3, h.cols() - c);
    block.leftCols(n) = h.middleCols(c, n);
    out.middleCols(c, n) = subsample(fine, coarse, block).leftCols(n);
  }
  return out;
}

bool on_nodes(const sphere::Grid& g, const Points& landmarks) {
  try {
    sphere::node_indices(g, landmarks);
    return true;
  } catch (const InvalidArgument&) {
    return false;
  }
}

}  // namespace

namespace {
void check_features(const sphere::Grid& grid, const FeatureTerm& ft) {
  ATLAS_REQUIRE(std::isfinite(ft.weight) && ft.weight >= 0, "register_surfaces: the feature weight must be finite and >= 0");
  if (!ft.source) return;
  ATLAS_REQUIRE(ft.target.rows() == grid.size(), "register_surfaces: the feature target has " + std::to_string(ft.target.rows()) +
                                                     " rows, the grid has " + std::to_string(grid.size()) + " nodes");
  ATLAS_REQUIRE(ft.target.cols() == ft.source->channels() && ft.target.cols() > 0,
                "register_surfaces: the feature target has " + std::to_string(ft.target.cols()) + " channels, its source " +
                    std::to_string(ft.source->channels()));
  if (!ft.target.allFinite()) throw NumericalError("register_surfaces: the feature target has non-finite values");
}
}  // namespace

struct RegistrationEnergy::Impl {
  Level lv;
  const sphere::SurfaceSource* src;
  FeatureTerm features;
};

RegistrationEnergy::RegistrationEnergy(const sphere::Grid& grid, const Points& f1, const sphere::SurfaceSource& f2, int L,
                                       FeatureTerm features)
    : impl_(std::make_unique<Impl>()) {
  ATLAS_REQUIRE(f1.rows() == grid.size(), "RegistrationEnergy: f1 does not match the grid");
  check_features(grid, features);
  impl_->features = std::move(features);
  if (impl_->features.active()) {
    impl_->lv.features = &impl_->features;
    impl_->lv.h1 = impl_->features.target;
  }
  impl_->lv.grid = grid;
  impl_->lv.q1 = qmap::q_map(grid, f1);
  impl_->lv.T = std::make_unique<basis::TangentTransform>(grid, L);
  impl_->lv.degree = L;
  impl_->src = &f2;
}
RegistrationEnergy::~RegistrationEnergy() = default;

double RegistrationEnergy::energy(const Points& G, const Rotation& O) const {
  return evaluate(impl_->lv, *impl_->src, G, O).E;
}

Eigen::VectorXd RegistrationEnergy::gradient(const Points& G, const Rotation& O, int L, GradientForm form) const {
  Level& lv = impl_->lv;
  ATLAS_REQUIRE(L >= 1 && L <= lv.T->max_degree(), "RegistrationEnergy::gradient: degree out of range");
  const int keep = lv.degree;
  lv.degree = L;
  const Eigen::VectorXd c = gradient_coeffs(lv, evaluate(lv, *impl_->src, G, O), O, form);
  lv.degree = keep;
  return c;
}

RegistrationResult register_surfaces(const sphere::Grid& grid, const Points& f1, const sphere::SurfaceSource& f2,
                                     const Points& landmarks, const Points& initial_gamma,
                                     const RegistrationOptions& o) {
  using clock = std::chrono::steady_clock;
  tune_allocator();
  const ThreadBudget budget;
  const auto t_start = clock::now();
  ATLAS_REQUIRE(f1.rows() == grid.size(), "register_surfaces: f1 has " + std::to_string(f1.rows()) +
                                              " rows, the grid has " + std::to_string(grid.size()) + " nodes");
  if (!f1.allFinite()) throw NumericalError("register_surfaces: f1 has non-finite values");
  ATLAS_REQUIRE(initial_gamma.rows() == 0 || initial_gamma.rows() == grid.size(),
                "register_surfaces: initial gamma does not match the grid");
  ATLAS_REQUIRE(!o.degrees.empty() && o.degrees.size() == o.max_iterations.size(),
                "register_surfaces: degrees and max_iterations must have the same, non-zero length");
  for (int L : o.degrees) ATLAS_REQUIRE(L >= 1 && L <= 40, "register_surfaces: degrees must be in [1, 40]");
  for (Eigen::Index k = 0; k < landmarks.rows(); ++k)
    ATLAS_REQUIRE(std::abs(landmarks.row(k).norm() - 1) < 1e-9, "register_surfaces: landmark positions must be unit vectors");
  check_features(grid, o.features);
  const FeatureTerm* features = o.features.active() ? &o.features : nullptr;
  // the feature term on the full grid at map Gm (initial and final energies)
  auto full_feature_energy = [&](const Points& Gm) {
    return features ? feature_energy(grid, features->weight, features->target, features->source->evaluate(Gm)) : 0.0;
  };

  RegistrationResult res;
  const bool constrained = landmarks.rows() > 0;
  const sphere::Grid coarse = sphere::level_grid(grid, o.coarse_factor);
  // A nested coarse grid is used when the landmarks are nodes of it too (they are pinned there);
  // a coarse grid that does not nest (sizes not divisible by the factor) has no landmark nodes:
  // its levels hold the landmarks through the constrained fields alone (they vanish there), and
  // the fine level pins them again.
  const bool nested = sphere::nests(grid, coarse);
  const bool coarse_pins = constrained && on_nodes(coarse, landmarks);
  const bool use_coarse = !(coarse == grid) && (!constrained || !nested || coarse_pins);
  const std::vector<int> fine_lm = constrained ? sphere::node_indices(grid, landmarks) : std::vector<int>();

  Points Gf = initial_gamma.rows() ? initial_gamma : grid.points();  // the map on the full grid
  // what gamma must hold at each landmark: the initial map's value there (the source's own
  // landmark position on S^2), or the standard position itself without an initial map
  Points lm_targets(landmarks.rows(), 3);
  for (size_t k = 0; k < fine_lm.size(); ++k) lm_targets.row(k) = Gf.row(fine_lm[k]);
  // The coarse levels move an increment psi on the coarse grid (the identity at first) and see
  // the map as Gf o psi at its nodes; Gf takes the increment when the levels reach the full grid.
  // From the identity (or its rotation by the search) that is the coarse map itself; from an
  // initial gamma the map keeps its fine detail. (Sampling the map down to the coarse grid and
  // interpolating it back lost that detail and lowered its Jacobian; repeated over the
  // warm-started log maps of a Karcher mean, it folded maps.)
  Points psi;      // the coarse levels' increment (empty: none under way)
  Points Gf_base;  // Gf when psi started
  std::optional<Rotation> rigid;  // set while Gf is this rotation of the identity (composition exact)
  if (!initial_gamma.rows()) rigid = Rotation::Identity();
  auto through = [&](const Points& p) {  // Gf_base o p, p on any grid
    if (rigid) return qmap::rotate(*rigid, p);
    Points out = sphere::interpolate(grid, Gf_base, p);
    for (Eigen::Index k = 0; k < out.rows(); ++k) out.row(k).normalize();
    return out;
  };
  sphere::Grid psi_grid = grid;
  // Gf o psi on the full grid (psi carried there through its displacement field). A composition
  // whose smallest Jacobian falls below the floor (the map's own detail meeting the increment's
  // compression, which the coarse grid does not see) takes part of the increment instead:
  // exp_s(t log_s psi(s)) for the largest t of 1, 0.9, 0.75, 0.5, 0.25, 0.125 that keeps it above.
  auto flush = [&]() {
    if (!psi.rows()) return;
    const Points psi_full = sphere::resample_map(psi_grid, psi, grid);
    const double floor = std::min(o.min_jacobian, sphere::min_jacobian(grid, Gf_base));
    Points next = Gf_base;
    double kept = 0;  // the fraction of the increment taken (0: none kept the floor)
    for (double t : {1.0, 0.9, 0.75, 0.5, 0.25, 0.125}) {
      Points p = psi_full;
      if (t < 1)
        for (int k = 0; k < grid.size(); ++k) {
          const Vec3 s = grid.points().row(k);
          p.row(k) = sphere::exp_map(s, t * sphere::log_map(s, psi_full.row(k).transpose())).normalized().transpose();
        }
      Points c = through(p);
      for (size_t k = 0; k < fine_lm.size(); ++k) c.row(fine_lm[k]) = lm_targets.row(k);
      if (sphere::min_jacobian(grid, c) > floor) {
        next = std::move(c);
        kept = t;
        break;
      }
    }
    res.coarse_fraction = std::min(res.coarse_fraction, kept);
    Gf = std::move(next);
    psi.resize(0, 3);
    rigid.reset();
  };
  Rotation O = Rotation::Identity();
  Points G;  // the map on the current level's grid: Gf, or Gf_base o psi
  Points Gf_start;  // the start (after the rotation search) and its rotation, kept if the levels end worse
  Rotation O_start = Rotation::Identity();

  std::vector<double> trace;
  int total_steps = 0;
  bool cancelled = false;
  bool converged_last = false;
  for (size_t li = 0; li < o.degrees.size(); ++li) {
    const auto t_level = clock::now();
    const bool last = li + 1 == o.degrees.size();
    Level lv;
    lv.grid = (last || !use_coarse) ? grid : coarse;
    lv.degree = o.degrees[li];
    lv.q1 = qmap::q_map(lv.grid, subsample(grid, lv.grid, f1));
    if (features) {
      lv.features = features;
      lv.h1 = lv.grid == grid ? features->target : transfer_columns(grid, lv.grid, features->target);
    }
    lv.T = std::make_unique<basis::TangentTransform>(lv.grid, lv.degree);
    if (constrained) {
      const ConstrainedBasis cb = constrained_basis(lv.degree, landmarks);
      lv.projector = cb.projector;
      lv.fields = static_cast<int>(cb.null_space.cols());
      if (lv.grid == grid || coarse_pins) lv.lm_nodes = sphere::node_indices(lv.grid, landmarks);
    }
    // bring Gf up to date: the coarse increment, or the previous full-grid level's map
    if (psi.rows() && !(psi_grid == lv.grid)) {
      flush();
    } else if (!psi.rows() && G.rows() == grid.size()) {
      Gf = G;
    }
    if (lv.grid == grid) {
      G = Gf;
    } else {
      if (!psi.rows()) {
        Gf_base = Gf;
        psi = lv.grid.points();
        psi_grid = lv.grid;
      }
      G = through(psi);
    }
    for (size_t k = 0; k < lv.lm_nodes.size(); ++k) G.row(lv.lm_nodes[k]) = lm_targets.row(k);

    // initial rotation (and, without landmarks, the icosahedral search) on the first level
    Eval e = evaluate(lv, f2, G, O);
    if (li == 0) {
      if (!constrained && o.rotation_search) {
        double best = std::numeric_limits<double>::infinity();
        const auto rots = sphere::icosahedral_rotations();
        for (size_t r = 0; r < rots.size(); ++r) {
          Points Gr = qmap::rotate(rots[r], G);
          Eval er = evaluate(lv, f2, Gr, Rotation::Identity());
          const Rotation Or = o.optimise_rotation ? qmap::optimal_rotation(lv.grid, lv.q1, er.q) : Rotation::Identity();
          const double E = q_energy(lv, er, Or) + er.Eh;
          if (E < best) {
            best = E;
            res.rotation_search_index = static_cast<int>(r);
          }
        }
        // the chosen rotation applies to the map itself (psi is still the identity)
        const Rotation R = rots[static_cast<size_t>(res.rotation_search_index)];
        if (rigid) rigid = Rotation(R * *rigid);
        Gf = qmap::rotate(R, Gf);
        if (psi.rows()) Gf_base = Gf;
        G = qmap::rotate(R, G);
      }
      // the start's rotation by Procrustes on the full grid, and its energy there (comparable with
      // final_energy): a warm start then begins exactly where the registration it continues ended,
      // whose last step is the same Procrustes
      const Points q1_full = lv.grid == grid ? lv.q1 : qmap::q_map(grid, f1);
      const Points q2_full = qmap::q_map(grid, f2.evaluate(Gf));
      if (o.optimise_rotation) O = qmap::optimal_rotation(grid, q1_full, q2_full);
      const Points d0 = q1_full - qmap::rotate(O, q2_full);
      res.initial_energy = sphere::inner(grid, d0, d0) + full_feature_energy(Gf);
      e = evaluate(lv, f2, G, O);
      trace.push_back(e.E);
      Gf_start = Gf;
      O_start = O;
    }
    LevelReport rep;
    rep.degree = lv.degree;
    rep.n_theta = lv.grid.n_theta();
    rep.n_phi = lv.grid.n_phi();
    rep.fields = constrained ? lv.fields
                             : basis::tangent_basis_size(lv.degree);
    rep.energy_start = e.E;
    const double cap = o.kappa * std::numbers::pi / (2.0 * lv.degree);
    // L-BFGS in the coefficients of the right-composed increment exp(sum x_i b_i): gradient of E
    // in those coordinates is -2 c (projected on the constrained fields); curvature pairs
    // (s, y) are kept across steps (the increments are re-based at the current map).
    struct Pair {
      Eigen::VectorXd s, y;
      double rho;
    };
    std::vector<Pair> mem;
    auto project = [&](const Eigen::VectorXd& x) { return constrained ? Eigen::VectorXd(lv.projector * x) : x; };
    Eigen::VectorXd grad = project(-2.0 * gradient_coeffs(lv, e, O, o.gradient));
    int small_steps = 0;
    bool converged = false;
    double last_min_jacobian = sphere::min_jacobian(lv.grid, G);
    bool sliding = false;  // the level's steepest descent was blocked by the floor (slide_on_floor)
    // the trial map's values at arbitrary points of the level's grid, as a step computes them at
    // the nodes (the floor's first-order model differentiates it)
    auto image = [&](const Points& pts) {
      Points m = sphere::interpolate(lv.grid, psi.rows() ? psi : G, pts);
      for (Eigen::Index k = 0; k < m.rows(); ++k) m.row(k).normalize();
      return psi.rows() ? through(m) : m;
    };
    for (int it = 0; it < o.max_iterations[li]; ++it) {
      bool turned = false, floor_failed = false;
      if (o.optimise_rotation && it > 0 && it % o.rotation_every == 0) {
        const Rotation On = qmap::optimal_rotation(lv.grid, lv.q1, e.q);
        const double En = q_energy(lv, e, On) + e.Eh;
        if (En < e.E) {
          O = On;
          e.E = En;
          trace.push_back(En);
          grad = project(-2.0 * gradient_coeffs(lv, e, O, o.gradient));
        }
      }
      // two-loop recursion: p = -H grad
      Eigen::VectorXd q = grad;
      std::vector<double> alpha(mem.size());
      for (int m = static_cast<int>(mem.size()) - 1; m >= 0; --m) {
        alpha[m] = mem[m].rho * mem[m].s.dot(q);
        q -= alpha[m] * mem[m].y;
      }
      if (!mem.empty()) q *= mem.back().s.dot(mem.back().y) / mem.back().y.squaredNorm();
      for (size_t m = 0; m < mem.size(); ++m) {
        const double beta = mem[m].rho * mem[m].y.dot(q);
        q += (alpha[m] - beta) * mem[m].s;
      }
      Eigen::VectorXd p = project(-q);
      double slope = grad.dot(p);
      if (!(slope < 0)) {  // not a descent direction: fall back to steepest descent
        mem.clear();
        p = -grad;
        slope = grad.dot(p);
      }
      if (!(slope < 0)) {
        converged = true;
        break;
      }
      if (sliding) {  // on the floor: turn the direction off the cells near it (floor_slide.h)
        const double floor = std::min(o.min_jacobian, last_min_jacobian);
        const auto cells = detail::cells_below(lv.grid, G, kSlideBand * floor, kSlideCells);
        if (cells.empty() && mem.empty()) {  // nothing near the floor to turn from: the blocked search again
          converged = true;
          break;
        }
        if (!cells.empty()) {
          std::vector<Eigen::VectorXd> cg = detail::ratio_gradients(lv.grid, lv.degree, cells, image, lv.lm_nodes);
          for (Eigen::VectorXd& c : cg) c = project(c);
          p = detail::nearest_in_cone(p, cg);
          slope = grad.dot(p);
          if (!(slope < 0) && !mem.empty()) {
            p = detail::nearest_in_cone(-grad, cg);
            slope = grad.dot(p);
            mem.clear();
          }
          if (!(slope < 0)) {  // no first-order descent keeps those cells: stationary on the floor
            converged = true;
            break;
          }
          turned = true;
        }
      }
      const Points v = synthesise(lv, p);
      const double vmax = v.rowwise().norm().maxCoeff();
      if (vmax < 1e-14) {
        converged = true;
        break;
      }
      double eps = std::min(mem.empty() ? cap / vmax : 1.0, cap / vmax);
      bool accepted = false;
      Eigen::VectorXd grad_new;
      // Backtracking: eps halves on an Armijo failure. On a Jacobian failure it goes to 80% of
      // where the smallest cell ratio, taken as linear in eps, meets the floor (between eps / 64
      // and eps / 2); when that is below eps / 64 at the first trial of a quasi-Newton direction,
      // the direction is blocked by the floor and the iteration restarts along steepest descent.
      // A map held at the floor otherwise spends most of its trials there (measured on a hand
      // pair: 398 of 478 fine-level trials were Jacobian failures, one halving at a time, and the
      // steps they ended in were ~1e-4 of the first). The smallest step is that of 14 halvings.
      const double eps_min = std::ldexp(eps, -13);
      for (int bt = 0; bt < 14 && eps >= eps_min; ++bt) {
        Points Pn, Gn;
        if (psi.rows()) {  // a coarse level: the increment moves, the map is Gf_base o psi
          Pn = sphere::compose_exp(lv.grid, psi, v, eps);
          for (int k : lv.lm_nodes) Pn.row(k) = psi.row(k);
          Gn = through(Pn);
        } else {
          Gn = sphere::compose_exp(lv.grid, G, v, eps);
        }
        for (size_t k = 0; k < lv.lm_nodes.size(); ++k) Gn.row(lv.lm_nodes[k]) = lm_targets.row(k);
        // a step keeps the map's smallest Jacobian above o.min_jacobian, or, from an initial
        // gamma already below it, no lower than it is now
        const double mj = sphere::min_jacobian(lv.grid, Gn);
        const double floor = std::min(o.min_jacobian, last_min_jacobian);
        if (mj <= floor) {
          floor_failed = true;
          const double drop = last_min_jacobian - mj;  // > 0: mj <= floor <= last_min_jacobian
          const double to_floor = drop > 0 ? 0.8 * eps * (last_min_jacobian - floor) / drop : 0.5 * eps;
          if (bt == 0 && !mem.empty() && to_floor < eps / 64) break;  // blocked
          eps = eps > eps_min ? std::max(std::clamp(to_floor, eps / 64, eps / 2), eps_min) : 0.5 * eps;
          continue;
        }
        Eval en = evaluate(lv, f2, Gn, O);
        if (en.E <= e.E + o.armijo * eps * slope) {
          last_min_jacobian = mj;
          const double rel = (e.E - en.E) / std::max(e.E, 1e-300);
          if (psi.rows()) psi = std::move(Pn);
          G = std::move(Gn);
          e = std::move(en);
          accepted = true;
          small_steps = rel < o.rel_tol ? small_steps + 1 : 0;
          break;
        }
        eps *= 0.5;
      }
      if (!accepted) {
        if (!mem.empty()) {  // retry once along steepest descent (also when blocked)
          mem.clear();
          continue;
        }
        if (o.slide_on_floor && floor_failed && !sliding) {  // blocked by the floor: slide along it
          sliding = true;
          continue;
        }
        converged = true;  // no descent possible at this level's resolution
        break;
      }
      if (turned) ++rep.slid;
      grad_new = project(-2.0 * gradient_coeffs(lv, e, O, o.gradient));
      Pair pr{eps * p, grad_new - grad, 0.0};
      const double sy = pr.s.dot(pr.y);
      if (sy > 1e-12 * pr.s.norm() * pr.y.norm()) {
        pr.rho = 1.0 / sy;
        mem.push_back(std::move(pr));
        if (mem.size() > 8) mem.erase(mem.begin());
      }
      grad = std::move(grad_new);
      trace.push_back(e.E);
      ++rep.iterations;
      ++total_steps;
      if (o.on_step) {
        RegistrationStep st;
        st.level = static_cast<int>(li);
        st.iteration = it;
        st.degree = lv.degree;
        st.energy = e.E;
        st.min_jacobian = last_min_jacobian;
        st.grid = &lv.grid;
        st.gamma = &G;
        if (!o.on_step(st)) {
          cancelled = true;
          break;
        }
      }
      if (small_steps >= 3) {
        converged = true;
        break;
      }
    }
    if (o.optimise_rotation) {
      const Rotation On = qmap::optimal_rotation(lv.grid, lv.q1, e.q);
      const double En = q_energy(lv, e, On) + e.Eh;
      if (En <= e.E) {
        O = On;
        e.E = En;
        trace.push_back(En);
      }
    }
    rep.energy_end = e.E;
    rep.seconds = std::chrono::duration<double>(clock::now() - t_level).count();
    res.levels.push_back(rep);
    converged_last = converged;
    if (cancelled) break;
  }
  // result on the full grid (a registration cancelled on a coarse level takes its increment now)
  if (psi.rows()) {
    flush();
  } else if (G.rows() == grid.size()) {
    Gf = G;
  }
  res.registered = qmap::rotate(O, f2.evaluate(Gf));
  const Points d = qmap::q_map(grid, f1) - qmap::q_map(grid, res.registered);
  res.final_feature_energy = full_feature_energy(Gf);
  res.final_energy = sphere::inner(grid, d, d) + res.final_feature_energy;
  if (res.final_energy > res.initial_energy && Gf_start.rows()) {
    // Steps that lower a coarse level's E can raise the full grid's (a warm start near its
    // optimum shows it): the registration never returns a map worse than its start.
    Gf = Gf_start;
    O = O_start;
    res.start_restored = true;
    res.registered = qmap::rotate(O, f2.evaluate(Gf));
    res.final_energy = res.initial_energy;
    res.final_feature_energy = full_feature_energy(Gf);
    trace.push_back(res.final_energy);
  }
  res.gamma = Gf;
  res.rotation = O;
  res.energy = Eigen::Map<const Eigen::VectorXd>(trace.data(), static_cast<Eigen::Index>(trace.size()));
  res.iterations = total_steps;
  res.min_jacobian = sphere::min_jacobian(grid, Gf);
  res.status = cancelled        ? RegistrationStatus::Cancelled
               : converged_last ? RegistrationStatus::Converged
                                : RegistrationStatus::MaxIterations;
  res.seconds = std::chrono::duration<double>(clock::now() - t_start).count();
  return res;
}

}  // namespace atlas::registration

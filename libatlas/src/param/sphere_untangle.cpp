#include "atlas/param/sphere_untangle.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/s2.h"
#include "untangle_terms.h"

namespace atlas::param {
namespace {

// Per-face constants of the reference triangle: edge Gram entries and the determinant.
struct RefFace {
  double q11, q12, q22;  // |q1|^2, q1.q2, |q2|^2 with q1 = r_b - r_a, q2 = r_c - r_a
  double area;           // chord area |q1 x q2| / 2
  double det;            // det[r_a, r_b, r_c] > 0
  double s = 0;          // 1 / (4 area^2), set by with_scale once the area is final
};

// r with its s set (the energy's per-face constant, computed once instead of per evaluation)
RefFace with_scale(RefFace r) {
  r.s = 1.0 / (4 * r.area * r.area);
  return r;
}

// det[u_a, u_b, u_c] of face f of layout U (> 0: positively oriented)
double face_det(const Faces& F, const Points& U, Eigen::Index f) {
  const Vec3 a = U.row(F(f, 0)), b = U.row(F(f, 1)), c = U.row(F(f, 2));
  return a.dot(b.cross(c));
}

// The edge Gram entries and chord area of triangle (a, b, c) (det left 0).
RefFace triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 q1 = b - a, q2 = c - a;
  return {q1.squaredNorm(), q1.dot(q2), q2.squaredNorm(), 0.5 * q1.cross(q2).norm(), 0.0};
}

// An equilateral triangle of the given area (det = 2 area, the small-triangle relation).
RefFace equilateral(double area) {
  const double l2 = 4 * area / std::sqrt(3.0);
  return {l2, 0.5 * l2, l2, area, 2 * area};
}

std::vector<RefFace> reference_faces(const Faces& F, const Points& R, UntangleOptions::Shapes shapes) {
  std::vector<RefFace> out(static_cast<size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = R.row(F(f, 0)), b = R.row(F(f, 1)), c = R.row(F(f, 2));
    RefFace& r = out[static_cast<size_t>(f)];
    r = triangle(a, b, c);
    r.det = a.dot(b.cross(c));
    ATLAS_REQUIRE(r.det > 0 && r.area > 0, "untangle_on_sphere: reference face " + std::to_string(f) +
                                               " is not positively oriented");
    // equal equilateral triangles covering the sphere (area 4 pi / #F each)
    if (shapes == UntangleOptions::Shapes::Uniform) r = equilateral(4 * std::numbers::pi / static_cast<double>(F.rows()));
    r = with_scale(r);
  }
  return out;
}

// The surface's triangles scaled to the sphere's total area 4 pi (det_ref = 2 area); a degenerate
// surface triangle takes an equilateral one of the mean area.
std::vector<RefFace> surface_faces(const Faces& F, const Points& X) {
  std::vector<RefFace> out(static_cast<size_t>(F.rows()));
  double total = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    out[static_cast<size_t>(f)] = triangle(X.row(F(f, 0)), X.row(F(f, 1)), X.row(F(f, 2)));
    total += out[static_cast<size_t>(f)].area;
  }
  ATLAS_REQUIRE(total > 0 && std::isfinite(total), "relax_towards_surface: the surface has no area");
  const double k = 4 * std::numbers::pi / total, mean = 4 * std::numbers::pi / static_cast<double>(F.rows());
  for (RefFace& r : out) {
    r.q11 *= k;
    r.q12 *= k;
    r.q22 *= k;
    r.area *= k;
    r.det = 2 * r.area;
    if (!(r.area > 1e-6 * mean) || !(r.q11 * r.q22 - r.q12 * r.q12 > 0)) r = equilateral(mean);
    r = with_scale(r);
  }
  return out;
}

double chi(double D, double eps) { return 0.5 * (D + std::sqrt(eps * eps + D * D)); }

// E_eps over `faces` (all when null) and (optionally) its gradient with respect to the rows of U
// (rows of vertices outside those faces are left as they are: zero when g was zeroed). The face
// terms are computed a block at a time in vectorised loops (untangle_terms.cpp; the same values as
// the formula of the header, operation for operation), then summed and scattered in face order.
double energy(const Faces& F, const Points& U, const std::vector<RefFace>& ref, double eps, double theta, Points* g,
              const std::vector<int>* faces = nullptr) {
  using detail::kTermBlock;
  double e = 0;
  const Eigen::Index nf = faces ? static_cast<Eigen::Index>(faces->size()) : F.rows();
  detail::TermBlock in;
  double term[kTermBlock], ga[3][kTermBlock], gb[3][kTermBlock], gc[3][kTermBlock];
  for (Eigen::Index i0 = 0; i0 < nf; i0 += kTermBlock) {
    const int n = static_cast<int>(std::min<Eigen::Index>(kTermBlock, nf - i0));
    for (int j = 0; j < n; ++j) {
      const Eigen::Index f = faces ? (*faces)[static_cast<size_t>(i0 + j)] : i0 + j;
      const RefFace& r = ref[static_cast<size_t>(f)];
      for (int k = 0; k < 3; ++k) {
        in.a[k][j] = U(F(f, 0), k);
        in.b[k][j] = U(F(f, 1), k);
        in.c[k][j] = U(F(f, 2), k);
      }
      in.q11[j] = r.q11;
      in.q12[j] = r.q12;
      in.q22[j] = r.q22;
      in.area[j] = r.area;
      in.det[j] = r.det;
      in.s[j] = r.s;
    }
    detail::face_terms(in, n, eps, theta, g != nullptr, term, ga, gb, gc);
    for (int j = 0; j < n; ++j) {
      e += term[j];
      if (!g) continue;
      const Eigen::Index f = faces ? (*faces)[static_cast<size_t>(i0 + j)] : i0 + j;
      const int ia = F(f, 0), ib = F(f, 1), ic = F(f, 2);
      for (int k = 0; k < 3; ++k) (*g)(ia, k) += ga[k][j];
      for (int k = 0; k < 3; ++k) (*g)(ib, k) += gb[k][j];
      for (int k = 0; k < 3; ++k) (*g)(ic, k) += gc[k][j];
    }
  }
  return e;
}

struct Flips {
  int count = 0;
  double min_ratio = std::numeric_limits<double>::infinity();
};

Flips flips(const Faces& F, const Points& U, const std::vector<RefFace>& ref) {
  Flips out;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const double d = face_det(F, U, f);
    if (!(d > 0)) ++out.count;
    // a non-finite d counts as the worst face (std::min would skip a NaN)
    out.min_ratio = std::isfinite(d) ? std::min(out.min_ratio, d / ref[static_cast<size_t>(f)].det)
                                     : -std::numeric_limits<double>::infinity();
  }
  return out;
}

// The free vertices' positions as normalise(p0 + t1 e1 + t2 e2), t in R^{2 #free}: a chart of
// (S^2)^#free around p0, recentred for every eps.
struct Chart {
  std::vector<int> free;
  Points p0, e1, e2;

  void centre(const Points& U) {
    const Eigen::Index n = static_cast<Eigen::Index>(free.size());
    p0.resize(n, 3);
    e1.resize(n, 3);
    e2.resize(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Vec3 p = U.row(free[static_cast<size_t>(k)]);
      Vec3 t1, t2;
      sphere::tangent_frame(p, t1, t2);
      p0.row(k) = p.transpose();
      e1.row(k) = t1.transpose();
      e2.row(k) = t2.transpose();
    }
  }
  void place(const Eigen::VectorXd& t, Points& U) const {
    for (size_t k = 0; k < free.size(); ++k) {
      const Eigen::Index i = static_cast<Eigen::Index>(k);
      const Vec3 y = Vec3(p0.row(i)) + t[2 * i] * Vec3(e1.row(i)) + t[2 * i + 1] * Vec3(e2.row(i));
      U.row(free[k]) = y.normalized().transpose();
    }
  }
  // gradient in t from the 3-d gradient at U = place(t)
  void pull_back(const Eigen::VectorXd& t, const Points& U, const Points& G, Eigen::VectorXd& gt) const {
    gt.resize(static_cast<Eigen::Index>(2 * free.size()));
    for (size_t k = 0; k < free.size(); ++k) {
      const Eigen::Index i = static_cast<Eigen::Index>(k);
      const Vec3 y = Vec3(p0.row(i)) + t[2 * i] * Vec3(e1.row(i)) + t[2 * i + 1] * Vec3(e2.row(i));
      const Vec3 p = U.row(free[k]);
      Vec3 gp = G.row(free[k]);
      gp = (gp - p * p.dot(gp)) / y.norm();
      gt[2 * i] = gp.dot(Vec3(e1.row(i)));
      gt[2 * i + 1] = gp.dot(Vec3(e2.row(i)));
    }
  }
};

bool any_tipped(const Faces& F, const Points& U, const std::vector<int>& faces) {
  for (int f : faces)
    if (!(face_det(F, U, f) > 0)) return true;
  return false;
}

// L-BFGS (two-loop recursion over the last `memory` pairs, Armijo backtracking) of E_eps over
// the chart of the free vertices, summed over `faces` (those that touch them). Not LBFGS++ (which
// the geodesic module uses): this line search must be able to refuse steps that tip a face over,
// and a failed line search ends a round instead of throwing.
struct Minimiser {
  const Faces& F;
  const std::vector<RefFace>& ref;
  double theta;
  int memory;

  // `touched`: the vertices of `faces`, each once (the gradient rows the energy adds to)
  double eval(const Points& X, Points* g, const std::vector<int>& faces, const std::vector<int>& touched, double eps) const {
    if (g)
      for (int v : touched) g->row(v).setZero();
    return energy(F, X, ref, eps, theta, g, &faces);
  }

  /// @return iterations taken; E_start and E_end the energies before and after.
  /// stop_untangled: stop as soon as no face is tipped over (checked every 25 iterations);
  /// keep_positive: the line search refuses steps that tip a face over (a barrier in practice).
  int run(Points& U, Chart& chart, const std::vector<int>& faces, double eps, int max_iter, double tol,
          bool stop_untangled, bool keep_positive, double& E_start, double& E_end) const {
    const Eigen::Index n = static_cast<Eigen::Index>(2 * chart.free.size());
    chart.centre(U);
    Eigen::VectorXd t = Eigen::VectorXd::Zero(n), gt, t_new, gt_new, d;
    Points G = Points::Zero(U.rows(), 3);
    std::vector<int> touched;
    {
      std::vector<char> seen(static_cast<size_t>(U.rows()), 0);
      for (int f : faces)
        for (int k = 0; k < 3; ++k)
          if (!seen[static_cast<size_t>(F(f, k))]) {
            seen[static_cast<size_t>(F(f, k))] = 1;
            touched.push_back(F(f, k));
          }
    }
    double E = eval(U, &G, faces, touched, eps);
    E_start = E_end = E;
    chart.pull_back(t, U, G, gt);
    std::deque<Eigen::VectorXd> S, Y;
    std::deque<double> rho;
    Points trial = U;
    Points G_trial = G;  // the gradient at the first trial point of a line search
    int iters = 0;
    for (int it = 0; it < max_iter; ++it) {
      d = -gt;
      std::vector<double> alpha(S.size());
      for (size_t k = S.size(); k-- > 0;) {
        alpha[k] = rho[k] * S[k].dot(d);
        d -= alpha[k] * Y[k];
      }
      if (!S.empty()) d *= S.back().dot(Y.back()) / Y.back().squaredNorm();
      else d *= 1e-3 / std::max(1e-300, gt.cwiseAbs().maxCoeff());  // first step: at most 1e-3 rad
      for (size_t k = 0; k < S.size(); ++k) {
        const double beta = rho[k] * Y[k].dot(d);
        d += (alpha[k] - beta) * S[k];
      }
      double slope = gt.dot(d);
      if (!(slope < 0)) {  // not a descent direction: restart from the gradient
        S.clear();
        Y.clear();
        rho.clear();
        d = -gt * (1e-3 / std::max(1e-300, gt.cwiseAbs().maxCoeff()));
        slope = gt.dot(d);
        if (!(slope < 0)) break;
      }
      double step = 1, E_new = E;
      bool ok = false, first = true, have_gradient = false;
      for (int ls = 0; ls < 30; ++ls, step *= 0.5) {
        t_new = t + step * d;
        chart.place(t_new, trial);
        if (keep_positive && any_tipped(F, trial, faces)) continue;
        // the first trial (usually accepted) with its gradient: the same energy, in the same order
        E_new = eval(trial, first ? &G_trial : nullptr, faces, touched, eps);
        have_gradient = first;
        first = false;
        if (E_new <= E + 1e-4 * step * slope) {
          ok = true;
          break;
        }
      }
      ++iters;
      if (!ok) {
        chart.place(t, trial);  // back to the last accepted point
        break;
      }
      if (have_gradient) G.swap(G_trial);
      else eval(trial, &G, faces, touched, eps);
      chart.pull_back(t_new, trial, G, gt_new);
      Eigen::VectorXd s = t_new - t, y = gt_new - gt;
      const double sy = s.dot(y);
      if (sy > 1e-12 * std::sqrt(s.squaredNorm() * y.squaredNorm())) {
        S.push_back(std::move(s));
        Y.push_back(std::move(y));
        rho.push_back(1 / sy);
        if (static_cast<int>(S.size()) > memory) {
          S.pop_front();
          Y.pop_front();
          rho.pop_front();
        }
      }
      const double dE = E - E_new;
      t.swap(t_new);
      gt.swap(gt_new);
      E = E_new;
      if (dE <= tol * std::abs(E)) break;
      // done as soon as no face is tipped over (the caller's relaxation takes over from there)
      if (stop_untangled && (it + 1) % 25 == 0) {
        chart.place(t, U);
        if (!any_tipped(F, U, faces)) break;
      }
    }
    chart.place(t, U);
    E_end = E;
    return iters;
  }
};

// The arguments' sizes and indices checked (InvalidArgument naming `who`); the held vertices as a mask.
std::vector<char> checked_inputs(const Faces& F, const Points& U, const std::vector<int>& fixed, const Points& other,
                                 const std::string& who, const std::string& what) {
  ATLAS_REQUIRE(U.rows() == other.rows(), who + ": layout and " + what + " sizes differ");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      ATLAS_REQUIRE(F(f, k) >= 0 && F(f, k) < U.rows(), who + ": a face names a vertex out of range");
  std::vector<char> is_fixed(static_cast<size_t>(U.rows()), 0);
  for (int v : fixed) {
    ATLAS_REQUIRE(v >= 0 && v < U.rows(), who + ": a fixed vertex is out of range");
    is_fixed[static_cast<size_t>(v)] = 1;
  }
  return is_fixed;
}

}  // namespace

double untangle_energy(const Faces& F, const Points& U, const Points& reference, double eps, const UntangleOptions& o,
                       Points* gradient) {
  checked_inputs(F, U, {}, reference, "untangle_energy", "reference");
  if (gradient) gradient->setZero(U.rows(), 3);
  return energy(F, U, reference_faces(F, reference, o.shapes), eps, o.theta, gradient);
}

UntangleStats untangle_on_sphere(const Faces& F, Points& U, const std::vector<int>& fixed, const Points& reference,
                                 const UntangleOptions& o) {
  const std::vector<char> is_fixed = checked_inputs(F, U, fixed, reference, "untangle_on_sphere", "reference");
  const std::vector<RefFace> ref = reference_faces(F, reference, o.shapes);
  UntangleStats st;
  Flips fl = flips(F, U, ref);
  st.flipped_before = fl.count;
  st.flipped_after = fl.count;
  st.min_ratio = fl.min_ratio;
  // nothing to do, or nothing that can be done (a non-finite position: the caller's failure)
  if (fl.count == 0 || !std::isfinite(fl.min_ratio)) return st;

  // vertex rings, for the active region
  std::vector<std::vector<int>> nb(static_cast<size_t>(U.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      nb[static_cast<size_t>(F(f, k))].push_back(F(f, (k + 1) % 3));
      nb[static_cast<size_t>(F(f, k))].push_back(F(f, (k + 2) % 3));
    }
  // only the free vertices within o.rings rings of a tipped-over face move (the region only grows,
  // so a later round never freezes what an earlier one moved); the energy is summed over the
  // faces that touch them (the rest is constant)
  std::vector<char> active(static_cast<size_t>(U.rows()), 0);
  Chart chart;
  std::vector<int> faces;
  auto grow = [&] {
    std::vector<int> front;
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      if (!(face_det(F, U, f) > 0))
        for (int k = 0; k < 3; ++k) front.push_back(F(f, k));
    std::vector<char> seen(static_cast<size_t>(U.rows()), 0);
    for (int v : front) seen[static_cast<size_t>(v)] = 1;
    for (int ring = 0; ring <= o.rings && !front.empty(); ++ring) {
      std::vector<int> next;
      for (int v : front) {
        if (!is_fixed[static_cast<size_t>(v)]) active[static_cast<size_t>(v)] = 1;
        if (ring < o.rings)
          for (int w : nb[static_cast<size_t>(v)])
            if (!seen[static_cast<size_t>(w)]) {
              seen[static_cast<size_t>(w)] = 1;
              next.push_back(w);
            }
      }
      front.swap(next);
    }
    chart.free.clear();
    for (Eigen::Index v = 0; v < U.rows(); ++v)
      if (active[static_cast<size_t>(v)]) chart.free.push_back(static_cast<int>(v));
    faces.clear();
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      if (active[static_cast<size_t>(F(f, 0))] || active[static_cast<size_t>(F(f, 1))] || active[static_cast<size_t>(F(f, 2))])
        faces.push_back(static_cast<int>(f));
  };

  // the paper's starting eps (relative to the reference's D = 1)
  double eps = std::sqrt(1e-12 + 0.04 * std::pow(std::min(fl.min_ratio, 0.0), 2));
  eps = std::max(eps, 1e-9);
  Minimiser mz{F, ref, o.theta, o.memory};
  for (int outer = 0; outer < o.max_outer && st.iterations < o.max_iterations; ++outer) {
    st.outer = outer + 1;
    grow();
    st.moved = static_cast<int>(chart.free.size());
    double E_start = 0, E = 0;
    st.iterations += mz.run(U, chart, faces, eps, std::min(o.max_inner, o.max_iterations - st.iterations), o.inner_tol,
                            /*stop_untangled=*/true, /*keep_positive=*/false, E_start, E);
    fl = flips(F, U, ref);
    st.flipped_after = fl.count;
    st.min_ratio = fl.min_ratio;
    if (fl.count == 0 || !std::isfinite(fl.min_ratio)) break;
    // the paper's eps update
    const double sigma = std::max(1 - E / E_start, 0.1);
    const double mu = (1 - sigma) * chi(fl.min_ratio, eps);
    if (fl.min_ratio < mu) eps = std::max(2 * std::sqrt(mu * (mu - fl.min_ratio)), 1e-12);
  }
  return st;
}

RelaxStats relax_towards_surface(const Faces& F, Points& U, const std::vector<int>& fixed, const Points& surface,
                                 int max_iterations, double theta) {
  const std::vector<char> is_fixed = checked_inputs(F, U, fixed, surface, "relax_towards_surface", "surface");
  std::vector<int> all(static_cast<size_t>(F.rows()));
  for (size_t f = 0; f < all.size(); ++f) all[f] = static_cast<int>(f);
  ATLAS_REQUIRE(!any_tipped(F, U, all), "relax_towards_surface: the layout has faces that are not positively oriented");
  const std::vector<RefFace> ref = surface_faces(F, surface);
  // the free vertices are those of F that are not held: rows that no face names (vertices of a
  // finer level not yet inserted, say) are neither moved nor read
  std::vector<char> in_faces(static_cast<size_t>(U.rows()), 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) in_faces[static_cast<size_t>(F(f, k))] = 1;
  Chart chart;
  for (Eigen::Index v = 0; v < U.rows(); ++v)
    if (in_faces[static_cast<size_t>(v)] && !is_fixed[static_cast<size_t>(v)]) chart.free.push_back(static_cast<int>(v));
  RelaxStats st;
  // eps far below every D of a valid layout: chi(D, eps) = D to round-off, and the line search
  // refuses any step that tips a face over
  constexpr double eps = 1e-12;
  const Minimiser mz{F, ref, theta, 8};
  st.iterations = mz.run(U, chart, all, eps, max_iterations, 1e-9, false, true, st.energy_before, st.energy_after);
  const double area = 4 * std::numbers::pi;
  st.energy_before /= area;
  st.energy_after /= area;
  return st;
}

}  // namespace atlas::param

#include "atlas/param/spherical_embedding.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "atlas/core/error.h"
#include "atlas/param/sphere_untangle.h"
#include "atlas/sphere/landmark_flow.h"
#include "atlas/sphere/s2.h"

namespace atlas::param {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// One half-edge collapse v -> u, enough to undo it.
struct Collapse {
  int v = -1, u = -1;
  int removed[2] = {-1, -1};
  std::vector<std::pair<int, int>> modified;  // (face, slot) where v was replaced by u
};

/// Symmetric 4x4 quadric, upper triangle.
struct Quadric {
  double q[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  void add_plane(const Vec3& n, double d, double w) {
    const double p[4] = {n.x(), n.y(), n.z(), d};
    int k = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i; j < 4; ++j) q[k++] += w * p[i] * p[j];
  }
  Quadric& operator+=(const Quadric& o) {
    for (int k = 0; k < 10; ++k) q[k] += o.q[k];
    return *this;
  }
  double eval(const Vec3& x) const {
    const double p[4] = {x.x(), x.y(), x.z(), 1.0};
    double s = 0;
    int k = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i; j < 4; ++j) s += (i == j ? 1.0 : 2.0) * q[k++] * p[i] * p[j];
    return s;
  }
};

class Embedder {
 public:
  Embedder(const mesh::TriMesh& m, double theta) : V_(m.V), F_(m.F), theta_(theta) {
    const int nv = static_cast<int>(V_.rows()), nf = static_cast<int>(F_.rows());
    vf_.assign(nv, {});
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vf_[F_(f, k)].push_back(f);
    metric_.resize(static_cast<size_t>(nf));
    for (int f = 0; f < nf; ++f) update_metric(f);
    face_alive_.assign(nf, 1);
    vert_alive_.assign(nv, 1);
    alive_ = nv;
    U_ = Points::Zero(nv, 3);
    step_.assign(nv, 0.0);
    fixed_.assign(nv, 0);
    protect_.assign(nv, 0);
  }

  // ---------------------------------------------------------------- simplification
  void simplify(EmbedStats& st) {
    const int nv = static_cast<int>(V_.rows());
    quad_.assign(nv, {});
    double total_area = 0;
    for (int f = 0; f < F_.rows(); ++f) {
      const Vec3 a = V_.row(F_(f, 0)), b = V_.row(F_(f, 1)), c = V_.row(F_(f, 2));
      Vec3 n = (b - a).cross(c - a);
      const double ar = 0.5 * n.norm();
      total_area += ar;
      if (ar <= 0) continue;
      n.normalize();
      for (int k = 0; k < 3; ++k) quad_[F_(f, k)].add_plane(n, -n.dot(a), ar);
    }
    length_weight_ = 0.1 * total_area / std::max<Eigen::Index>(1, F_.rows());
    version_.assign(nv, 0);
    for (int pass = 0; pass < 2 && alive_ > 4; ++pass) {
      const bool geometric = pass == 0;
      for (;;) {
        const int before = alive_;
        run_queue(geometric, st);
        if (alive_ <= 4 || alive_ == before) break;  // a reseed that changed nothing: done
      }
    }
    if (alive_ != 4) throw NumericalError("spherical embedding: simplification stopped at " + std::to_string(alive_) +
                                          " vertices (the mesh is not a triangulated sphere)");
    st.collapses = static_cast<int>(collapses_.size());
  }

  // ---------------------------------------------------------------- embedding
  void embed_base() {
    std::vector<int> base;
    for (int v = 0; v < V_.rows(); ++v)
      if (vert_alive_[v]) base.push_back(v);
    const double s = 1.0 / std::sqrt(3.0);
    const Vec3 t[4] = {Vec3(s, s, s), Vec3(s, -s, -s), Vec3(-s, s, -s), Vec3(-s, -s, s)};
    for (int k = 0; k < 4; ++k) U_.row(base[k]) = t[k].transpose();
    int f0 = -1;
    for (int f = 0; f < F_.rows() && f0 < 0; ++f)
      if (face_alive_[f]) f0 = f;
    if (det(f0) < 0) {
      const Eigen::RowVector3d tmp = U_.row(base[0]);
      U_.row(base[0]) = U_.row(base[1]);
      U_.row(base[1]) = tmp;
    }
    for (int f = 0; f < F_.rows(); ++f)
      if (face_alive_[f] && det(f) <= 0) throw NumericalError("spherical embedding: the base tetrahedron is not consistently oriented");
  }

  /// Landmarks stay vertices while the mesh has more than `floor` vertices.
  void protect(const std::vector<int>& vs, int floor) {
    for (int v : vs) protect_.at(v) = 1;
    protect_floor_ = floor;
    protected_ = vs;
  }

  /// The staged warp failed even at full resolution (`left` faces tipped over).
  struct PlacementFailed {
    int left;
  };

  /// How the landmarks are placed: the staged warp on the coarse mesh, the flow checked step by
  /// step on a finer level, or (the last resort) the flow applied to the untangle_level level of
  /// the unconstrained embedding followed by untangling.
  enum class Placement { Staged, Flow, Untangle };

  /// Refinement with the landmarks placed as `how` says.
  /// @throws PlacementFailed when the staged warp fails at full resolution, NumericalError when
  ///         the checked flow or the untangling fails.
  void refine(const EmbedOptions& o, EmbedStats& st, Placement how) {
    const bool use_flow = how == Placement::Flow;
    const int nv = static_cast<int>(V_.rows());
    int hook_at = std::min(protect_floor_, nv);
    bool hooked = false;
    // the flow runs where the mesh is fine enough that its triangles are small against the
    // flow's support (the landmark level is too coarse: triangles there span up to 80 degrees)
    if (use_flow) hook_at = std::min(nv, std::max(hook_at, o.flow_level));
    // moves the landmarks onto their targets in stages; returns the faces left tipped over (0 =
    // done) after undoing everything when a stage cannot be untangled even in small steps
    auto hook = [&]() -> int {
      if (!o.on_landmark_level || protected_.empty()) return 0;
      const Points start = U_;
      for (int v : protected_) fixed_[v] = 1;
      // a stage that tips over faces that cannot be untangled is undone and retried in two
      // halves (down to 1/64 of the way)
      const double base = 1.0 / std::max(1, o.landmark_stages);
      double t = 0, step = base;
      while (t < 1.0) {
        const double to = std::min(1.0, t + step);
        const Points saved = U_;
        o.on_landmark_level(U_, t, to);
        for (Eigen::Index v = 0; v < U_.rows(); ++v)
          if (vert_alive_[v]) U_.row(v).normalize();
        const int left = untangle(20);
        if (left > 0) {
          U_ = saved;
          step *= 0.5;
          if (step < 1.0 / 64) {
            U_ = start;
            for (int v : protected_) fixed_[v] = 0;
            return left;
          }
          continue;
        }
        update_scale();
        sweeps(o.level_sweeps, st);
        t = to;
        step = std::min(base, 2 * step);
      }
      return 0;
    };
    // the robust path: the landmark flow at the landmark level (where every triangle is still
    // fat), then relaxation with the landmarks held
    auto run_flow = [&] {
      const auto t1 = Clock::now();
      Points targets = o.on_landmark_flow(U_);
      for (Eigen::Index v = 0; v < U_.rows(); ++v)
        if (vert_alive_[v]) U_.row(v).normalize();
      // a smooth map tips over flat or needle-like triangles (the mesh has some, and the
      // embedding copies them), so the flow runs on a layout relaxed towards a uniform
      // triangulation (equal equilateral triangles); the true energy comes back afterwards
      round_ = true;
      update_scale();
      sweeps(o.flow_sweeps, st);
      try {
        flow_landmarks(sphere::normalised_rows(targets), st);
      } catch (...) {
        round_ = false;
        throw;
      }
      round_ = false;
      update_scale();
      sweeps(o.flow_sweeps, st);
      st.seconds_flow += seconds_since(t1);
      hooked = true;
    };
    // on failure the landmarks are tried again on a finer level, where more vertices separate them
    if (how == Placement::Untangle) hook_at = std::min(nv, std::max(hook_at, o.untangle_level));
    auto try_hook = [&] {
      if (how == Placement::Untangle) {
        if (!hooked && alive_ >= hook_at) {
          place_by_untangling(o, st);
          hooked = true;
        }
        return;
      }
      if (hooked || alive_ < hook_at) return;
      if (use_flow) {
        const Points saved = U_;
        try {
          run_flow();
          return;
        } catch (const NumericalError&) {
          U_ = saved;
          for (int v : protected_) fixed_[v] = 0;
          if (alive_ >= nv) throw;
          hook_at = std::min(nv, 2 * alive_);
          return;
        }
      }
      const int left = hook();
      if (left == 0) {
        hooked = true;
        return;
      }
      if (alive_ >= nv) throw PlacementFailed{left};
      hook_at = std::min(nv, 2 * alive_);
    };
    update_scale();
    sweeps(o.level_sweeps, st);
    try_hook();
    int next_level = static_cast<int>(std::ceil(alive_ * o.level_growth));
    for (auto it = collapses_.rbegin(); it != collapses_.rend(); ++it) {
      split(*it);
      try_hook();
      if (alive_ >= next_level && alive_ <= o.working_size) {
        update_scale();
        sweeps(o.level_sweeps, st);
        next_level = static_cast<int>(std::ceil(alive_ * o.level_growth));
      }
    }
    update_scale();
    sweeps(o.final_sweeps, st);
  }

  // ---------------------------------------------------------------- landmark flow
  /// The last resort, on the current level of the embedding made without the landmark constraint: the
  /// rotation (on_landmark_flow), then the continuous landmark flow (a diffeomorphism of S^2)
  /// applied to every vertex, the landmarks set exactly on their targets and held, the faces
  /// whose straight edges the smooth map tipped over untangled by param/sphere_untangle.h (equal
  /// triangles as the reference shapes), a global relaxation towards the surface's triangles,
  /// then `flow_sweeps` sweeps of the true energy. @throws NumericalError if faces stay tipped over.
  void place_by_untangling(const EmbedOptions& o, EmbedStats& st) {
    const auto t1 = Clock::now();
    const Points targets = sphere::normalised_rows(o.on_landmark_flow(U_));
    // the current level: its vertices and faces
    std::vector<int> verts;
    for (Eigen::Index v = 0; v < U_.rows(); ++v)
      if (vert_alive_[v]) {
        U_.row(v).normalize();
        verts.push_back(static_cast<int>(v));
      }
    Faces F(alive_faces(), 3);
    for (Eigen::Index f = 0, k = 0; f < F_.rows(); ++f)
      if (face_alive_[f]) F.row(k++) = F_.row(f);
    const int n = static_cast<int>(protected_.size());
    Points from(n, 3);
    for (int k = 0; k < n; ++k) from.row(k) = U_.row(protected_[k]);
    const Points reference = U_;
    const sphere::FlowOptions fo;
    st.flow_legs += static_cast<int>(sphere::plan_landmark_flow(from, targets, fo).size());
    Points pts(static_cast<Eigen::Index>(verts.size()), 3);
    for (size_t i = 0; i < verts.size(); ++i) pts.row(static_cast<Eigen::Index>(i)) = U_.row(verts[i]);
    pts = sphere::landmark_flow(pts, from, targets, fo);
    for (size_t i = 0; i < verts.size(); ++i) U_.row(verts[i]) = pts.row(static_cast<Eigen::Index>(i));
    for (int k = 0; k < n; ++k) U_.row(protected_[k]) = targets.row(k);
    for (int v : protected_) fixed_[v] = 1;
    const UntangleStats us = untangle_on_sphere(F, U_, protected_, reference);
    st.untangle_path = 1;
    st.untangled_faces = us.flipped_before;
    st.untangle_iterations = us.iterations;
    if (us.flipped_after > 0)
      throw NumericalError("untangling: after the flow on the " + std::to_string(verts.size()) + "-vertex level " +
                           std::to_string(us.flipped_after) + " faces stay tipped over (" +
                           std::to_string(us.flipped_before) + " before)");
    // the untangling compared faces with equal triangles; spread the distortion out again over
    // the whole sphere (a global step that local sweeps take long to make), then the true energy
    if (o.untangle_relax_iterations > 0) relax_towards_surface(F, U_, protected_, V_, o.untangle_relax_iterations);
    update_scale();
    sweeps(o.flow_sweeps, st);
    st.seconds_flow += seconds_since(t1);
  }

  int alive_faces() const {
    int k = 0;
    for (Eigen::Index f = 0; f < F_.rows(); ++f) k += face_alive_[f] ? 1 : 0;
    return k;
  }

  /// Carries the landmarks (protected_, in order) onto `targets` along the legs of
  /// sphere::plan_landmark_flow: each step moves the vertices near the moving landmark and is
  /// kept only if every face stays positively oriented; otherwise it is halved, and once small the
  /// free vertices of the faces it would tip over are moved to their star's kernel centroid (the
  /// kernel holds the current, valid position, so this never tips a face either). The landmarks
  /// end exactly on the targets and are held from then on.
  void flow_landmarks(const Points& targets, EmbedStats& st) {
    const int n = static_cast<int>(protected_.size());
    Points from(n, 3);
    for (int k = 0; k < n; ++k) from.row(k) = U_.row(protected_[k]);
    const sphere::FlowOptions fo;

    const auto legs = sphere::plan_landmark_flow(from, targets, fo);
    for (int v : protected_) fixed_[v] = 1;
    const int nv = static_cast<int>(U_.rows());
    std::vector<int> moved, bad;
    std::vector<Eigen::RowVector3d> old;
    std::vector<char> mark(static_cast<size_t>(F_.rows()), 0);
    for (const sphere::FlowLeg& leg : legs) {
      const int lv = protected_[static_cast<size_t>(leg.landmark)];
      const double hmax = std::min(1.0, fo.step_fraction) * sphere::max_flow_step(leg.radius);
      double done = 0, h = hmax, since_relax = 0;
      int repairs_here = 0;
      while (done < leg.angle) {
        const double th = std::min(h, leg.angle - done);
        const bool last = done + th >= leg.angle;
        const Vec3 c = sphere::rotate_about(leg.from, leg.axis, done);
        const Vec3 c_next = last ? leg.to : sphere::rotate_about(leg.from, leg.axis, done + th);
        moved.clear();
        old.clear();
        for (int v = 0; v < nv; ++v) {
          if (!vert_alive_[v]) continue;
          const Vec3 x = U_.row(v);
          if (!((x - c).norm() < leg.radius)) continue;
          moved.push_back(v);
          old.push_back(U_.row(v));
          const Vec3 y = v == lv ? c_next : sphere::flow_step(x, c, leg.axis, th, leg.radius);
          U_.row(v) = y.transpose();
        }
        bad.clear();
        for (int v : moved)
          for (int f : vf_[v])
            if (!mark[static_cast<size_t>(f)]) {
              mark[static_cast<size_t>(f)] = 1;
              if (!(det(f) > 0)) bad.push_back(f);
            }
        for (int v : moved)
          for (int f : vf_[v]) mark[static_cast<size_t>(f)] = 0;
        if (bad.empty()) {
          // spread out what the step compressed ahead of the landmark and stretched behind it
          for (int pass = 0; pass < flow_relax_; ++pass)
            for (int v : moved)
              if (!fixed_[v]) relax_vertex(v, 1);
          done = last ? leg.angle : done + th;
          h = std::min(hmax, 2 * h);
          st.flow_steps++;
          // the landmark carries its neighbourhood along, stretching what lies between it and
          // the fixed rim: a global relaxation every quarter radius spreads that out
          since_relax += th;
          if (since_relax >= 0.25 * leg.radius) {
            since_relax = 0;
            sweeps(global_sweeps_, st);
          }
          continue;
        }
        if (th <= hmax / 8) {
          // a small step that still tips a few faces over: untangle them in the moved state (their
          // free vertices go into the kernels of their stars, which a small step leaves star-shaped)
          const Points before = U_;
          if (untangle(10) == 0) {
            done = last ? leg.angle : done + th;
            st.flow_steps++;
            st.flow_repairs++;
            continue;
          }
          U_ = before;
        }
        for (size_t i = 0; i < moved.size(); ++i) U_.row(moved[i]) = old[i];
        h *= 0.5;
        if (h >= hmax / 64) continue;
        // the step keeps tipping these faces over: make their stars rounder, then try again
        if (++repairs_here > 200)
          throw NumericalError("the checked landmark flow tips over " + std::to_string(bad.size()) + " faces near landmark " +
                               std::to_string(leg.landmark + 1) + " that could not be repaired");
        repair_faces(bad, repairs_here > 4);
        st.flow_repairs++;
        h = hmax / 8;
      }
      U_.row(lv) = leg.to.transpose();
    }
    st.flow_legs += static_cast<int>(legs.size());
  }

  // ---------------------------------------------------------------- relaxation
  void set_embedding(const Points& u) { U_ = u; }
  void set_fixed(const std::vector<int>& fixed) {
    for (int v : fixed) fixed_.at(v) = 1;
  }
  const Points& embedding() const { return U_; }

  void update_scale() {
    double sa = 0, ss = 0;
    int nf = 0;
    for (int f = 0; f < F_.rows(); ++f) {
      if (!face_alive_[f]) continue;
      sa += surface_area(f);
      ss += 0.5 * det(f);
      ++nf;
    }
    scale_ = ss / sa;
    mean_area_ = sa / std::max(1, nf);
  }

  int sweeps(int n, EmbedStats& st) {
    int moved = 0;
    for (int s = 0; s < n; ++s) {
      moved = 0;
      for (int v = 0; v < V_.rows(); ++v)
        if (vert_alive_[v] && !fixed_[v]) moved += relax_vertex(v, 1);
      st.sweeps++;
    }
    return moved;
  }

  /// Sweeps whose vertex moves also lower weight * S_v * |p - t_v|^2 / L_v^2 (S_v the surface area
  /// of v's star, L_v its ring's mean chord at the sweep's start, t_v the row of the targets that
  /// `update` writes before each sweep). @return the sweeps run.
  int pull_sweeps(int n, double weight, const std::function<bool(const Points&, Points&)>& update, EmbedStats& st) {
    const int nv = static_cast<int>(V_.rows());
    std::vector<double> star_area(static_cast<size_t>(nv), 0.0);
    for (int f = 0; f < F_.rows(); ++f)
      if (face_alive_[f])
        for (int k = 0; k < 3; ++k) star_area[static_cast<size_t>(F_(f, k))] += surface_area(f);
    Points target(nv, 3);
    pull_w_.assign(static_cast<size_t>(nv), 0.0);
    int run = 0;
    for (; run < n; ++run) {
      target = U_;  // rows the update leaves alone: no pull
      if (!update(U_, target)) break;
      ATLAS_REQUIRE(target.rows() == nv && target.cols() == 3 && target.allFinite(),
                    "relax_towards: the targets must be #V x 3 finite values");
      for (int v = 0; v < nv; ++v) {
        const double L = ring_length(v);
        pull_w_[static_cast<size_t>(v)] = L > 0 ? weight * star_area[static_cast<size_t>(v)] / (L * L) : 0.0;
      }
      pull_target_ = &target;
      for (int v = 0; v < nv; ++v)
        if (vert_alive_[v] && !fixed_[v]) relax_vertex(v, 1);
      pull_target_ = nullptr;
      st.sweeps++;
    }
    return run;
  }

  /// Move the free vertices of negatively oriented faces to the centroid of their star's kernel,
  /// repeatedly. @return the number of faces still not positively oriented.
  int untangle(int max_rounds) {
    for (int round = 0; round < max_rounds; ++round) {
      std::vector<int> bad;
      for (int f = 0; f < F_.rows(); ++f)
        if (face_alive_[f] && !(det(f) > 0))
          for (int k = 0; k < 3; ++k)
            if (!fixed_[F_(f, k)]) bad.push_back(F_(f, k));
      if (bad.empty()) return 0;
      if (round >= max_rounds / 2) {  // widen to the rings of the offending vertices
        std::vector<int> nb, wide = bad;
        for (int v : bad) {
          neighbours(v, nb);
          for (int w : nb)
            if (!fixed_[w]) wide.push_back(w);
        }
        bad.swap(wide);
      }
      std::sort(bad.begin(), bad.end());
      bad.erase(std::unique(bad.begin(), bad.end()), bad.end());
      for (int v : bad) {
        Vec3 q;
        // the kernel around the normalised mean of the ring (the vertex itself may lie outside it)
        Vec3 c = Vec3::Zero();
        for (int f : vf_[v])
          for (int k = 0; k < 3; ++k)
            if (F_(f, k) != v) c += Vec3(U_.row(F_(f, k)));
        if (!(c.norm() > 0)) continue;
        if (kernel_centroid(v, c.normalized(), q, false)) U_.row(v) = q.transpose();
      }
    }
    int left = 0;
    for (int f = 0; f < F_.rows(); ++f)
      if (face_alive_[f] && !(det(f) > 0)) ++left;
    return left;
  }

  double total_energy(double& area) const {
    double e = 0;
    area = 0;
    for (int f = 0; f < F_.rows(); ++f) {
      if (!face_alive_[f]) continue;
      e += face_energy(f, -1, Vec3::Zero());
      area += surface_area(f);
    }
    return e;
  }

 private:
  Points V_;  // surface positions (never change)
  Faces F_;   // current connectivity (changes during simplification and back)
  /// Per face of F_: the surface triangle's area and the Gram entries of its edges from vertex 0
  /// (q1 = x1 - x0, q2 = x2 - x0), kept in step with F_ by update_metric
  struct FaceMetric {
    double area, q11, q22, q12;
  };
  std::vector<FaceMetric> metric_;
  double theta_;
  bool round_ = false;  // energy against equal equilateral triangles (during the landmark flow)
  double mean_area_ = 0;
  int flow_relax_ = 1, global_sweeps_ = 2;
  std::vector<std::vector<int>> vf_;
  std::vector<char> face_alive_, vert_alive_, fixed_;
  int alive_ = 0;
  Points U_;
  std::vector<double> step_;
  const Points* pull_target_ = nullptr;  // pull_sweeps: the targets, and each vertex's weight
  std::vector<double> pull_w_;
  double scale_ = 1.0;
  // simplification state
  std::vector<Quadric> quad_;
  std::vector<unsigned> version_;
  std::vector<Collapse> collapses_;
  double length_weight_ = 0;
  std::vector<char> protect_;
  std::vector<int> protected_;
  int protect_floor_ = std::numeric_limits<int>::max();

  struct Candidate {
    double cost;
    int v, u;
    unsigned sv, su;
    bool operator<(const Candidate& o) const {  // min-heap on cost, ties by (v, u) for determinism
      if (cost != o.cost) return cost > o.cost;
      if (v != o.v) return v > o.v;
      return u > o.u;
    }
  };

  double surface_area(int f) const { return metric_[static_cast<size_t>(f)].area; }  // update_metric's, the same bits
  double det(int f) const {
    const Vec3 a = U_.row(F_(f, 0)), b = U_.row(F_(f, 1)), c = U_.row(F_(f, 2));
    return a.dot(b.cross(c));
  }

  /// The surface side of face f's energy, which only its connectivity changes: computed again
  /// wherever F_(f, .) is (collapse, split), so face_energy reads it instead of recomputing it at
  /// every trial position (the same operations on the same values: the same bits).
  void update_metric(int f) {
    const Vec3 x0 = V_.row(F_(f, 0)), q1 = Vec3(V_.row(F_(f, 1))) - x0, q2 = Vec3(V_.row(F_(f, 2))) - x0;
    metric_[static_cast<size_t>(f)] = {0.5 * q1.cross(q2).norm(), q1.squaredNorm(), q2.squaredNorm(), q1.dot(q2)};
  }

  /// Energy of face f, with vertex `who` (or -1) moved to `p` on the sphere.
  double face_energy(int f, int who, const Vec3& p) const {
    const int i0 = F_(f, 0), i1 = F_(f, 1), i2 = F_(f, 2);
    const Vec3 u0 = i0 == who ? p : Vec3(U_.row(i0)), u1 = i1 == who ? p : Vec3(U_.row(i1)),
               u2 = i2 == who ? p : Vec3(U_.row(i2));
    const Vec3 p1 = u1 - u0, p2 = u2 - u0;
    const Vec3 n = p1.cross(p2);
    const double d = n.dot(u0 + u1 + u2);
    const double det2 = n.squaredNorm();
    if (!(d > 0) || !(det2 > 1e-300)) return kInf;
    const FaceMetric& m = metric_[static_cast<size_t>(f)];
    const double A = round_ ? mean_area_ : m.area;
    if (!(A > 0)) return 0.0;  // a degenerate surface triangle carries no energy
    const double a = 0.5 * std::sqrt(det2);
    double tr;
    if (round_) {  // the surface triangle replaced by an equilateral one of the mean area
      const double l2 = 4 * A / std::sqrt(3.0);
      tr = l2 * (p2.squaredNorm() - p1.dot(p2) + p1.squaredNorm()) / det2;
    } else {
      tr = (m.q11 * p2.squaredNorm() - 2 * m.q12 * p1.dot(p2) + m.q22 * p1.squaredNorm()) / det2;
    }
    const double sigma_raw = A / a;      // G g before normalisation
    const double conformal = tr / sigma_raw;  // G/g + g/G
    // the area term uses det/2 = a * h (h: distance of the chord plane from the origin), which
    // equals the chord area for small triangles and goes to 0 when a large triangle approaches a
    // great circle, so the barrier also holds there
    const double sigma = A / (d / 6.0) * scale_;
    // (sigma + 1/sigma)^theta; the default theta = 2 as a product: correctly rounded, where pow is
    // not always, and pow was half the embedding's time (docs/parameterisation.md, "Measured")
    const double base = sigma + 1.0 / sigma;
    const double area = theta_ == 1.0 ? base : theta_ == 2.0 ? base * base : std::pow(base, theta_);
    return A * conformal * area;
  }

  double star_energy(int v, const Vec3& p) const {
    double e = 0;
    for (int f : vf_[v]) {
      e += face_energy(f, v, p);
      if (e == kInf) return kInf;
    }
    if (pull_target_) e += pull_w_[static_cast<size_t>(v)] * (p - Vec3(pull_target_->row(v))).squaredNorm();
    return e;
  }

  double ring_length(int v) const {
    double s = 0;
    int n = 0;
    const Vec3 p = U_.row(v);
    for (int f : vf_[v])
      for (int k = 0; k < 3; ++k)
        if (F_(f, k) != v) {
          s += (Vec3(U_.row(F_(f, k))) - p).norm();
          ++n;
        }
    return n ? s / n : 0.0;
  }

  /// Up to `iters` gradient steps of vertex v on its star energy; returns 1 if it moved.
  int relax_vertex(int v, int iters) {
    int moved = 0;
    for (int it = 0; it < iters; ++it) {
      const Vec3 p = U_.row(v);
      const double e0 = star_energy(v, p);
      if (!(e0 < kInf)) return moved;
      Vec3 e1 = std::abs(p.x()) < 0.9 ? Vec3::UnitX().cross(p) : Vec3::UnitY().cross(p);
      e1.normalize();
      const Vec3 e2 = p.cross(e1);
      const double L = ring_length(v);
      double h = 1e-4 * L;
      double g1 = 0, g2 = 0;
      for (int tries = 0; tries < 4; ++tries) {
        const double a = star_energy(v, (p + h * e1).normalized()), b = star_energy(v, (p - h * e1).normalized());
        const double c = star_energy(v, (p + h * e2).normalized()), d = star_energy(v, (p - h * e2).normalized());
        if (a < kInf && b < kInf && c < kInf && d < kInf) {
          g1 = (a - b) / (2 * h);
          g2 = (c - d) / (2 * h);
          break;
        }
        h *= 0.1;
      }
      const double gn = std::hypot(g1, g2);
      if (!(gn > 0)) return moved;
      const Vec3 dir = -(g1 * e1 + g2 * e2) / gn;
      double s = step_[v] > 0 ? std::min(2.0 * step_[v], 0.5 * L) : 0.1 * L;
      bool ok = false;
      for (int k = 0; k < 12; ++k, s *= 0.5) {
        const Vec3 q = (p + s * dir).normalized();
        if (star_energy(v, q) < e0) {
          U_.row(v) = q.transpose();
          ok = true;
          break;
        }
      }
      step_[v] = s;
      if (!ok) return moved;
      moved = 1;
    }
    return moved;
  }

  /// The free vertices of `faces` (and, when `wide`, of their rings) move to the kernel centroid
  /// of their star, then take a few relaxation steps; every star stays positively oriented.
  void repair_faces(const std::vector<int>& faces, bool wide) {
    std::vector<int> vs, nb;
    for (int f : faces)
      for (int k = 0; k < 3; ++k) {
        const int v = F_(f, k);
        if (!fixed_[v]) vs.push_back(v);
        if (wide) {
          neighbours(v, nb);
          for (int w : nb)
            if (!fixed_[w]) vs.push_back(w);
        }
      }
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    for (int v : vs) {
      Vec3 c = Vec3::Zero();
      for (int f : vf_[v])
        for (int k = 0; k < 3; ++k)
          if (F_(f, k) != v) c += Vec3(U_.row(F_(f, k)));
      Vec3 q;
      if (c.norm() > 0 && kernel_centroid(v, c.normalized(), q)) U_.row(v) = q.transpose();
    }
    for (int v : vs) {
      step_[v] = 0;
      relax_vertex(v, 3);
    }
  }

  // ---------------------------------------------------------------- collapse machinery
  void neighbours(int v, std::vector<int>& out) const {
    out.clear();
    for (int f : vf_[v])
      for (int k = 0; k < 3; ++k)
        if (F_(f, k) != v) out.push_back(F_(f, k));
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  bool legal(int v, int u, bool geometric) const {
    if (!vert_alive_[v] || !vert_alive_[u] || alive_ <= 4) return false;
    if (protect_[v] && alive_ > protect_floor_) return false;
    std::vector<int> nv, nu;
    neighbours(v, nv);
    if (!std::binary_search(nv.begin(), nv.end(), u)) return false;
    neighbours(u, nu);
    std::vector<int> common;
    std::set_intersection(nv.begin(), nv.end(), nu.begin(), nu.end(), std::back_inserter(common));
    if (common.size() != 2) return false;  // link condition: keeps the surface a manifold sphere
    if (!geometric) return true;
    const Vec3 xu = V_.row(u);
    for (int f : vf_[v]) {
      if (F_(f, 0) == u || F_(f, 1) == u || F_(f, 2) == u) continue;
      Vec3 x[3], y[3];
      for (int k = 0; k < 3; ++k) {
        x[k] = V_.row(F_(f, k));
        y[k] = F_(f, k) == v ? xu : x[k];
      }
      const Vec3 n0 = (x[1] - x[0]).cross(x[2] - x[0]), n1 = (y[1] - y[0]).cross(y[2] - y[0]);
      const double l = (y[1] - y[0]).squaredNorm() + (y[2] - y[1]).squaredNorm() + (y[0] - y[2]).squaredNorm();
      if (n1.norm() < 0.02 * l) return false;             // new triangle too thin
      if (n0.dot(n1) <= 0.2 * n0.norm() * n1.norm()) return false;  // normal turns by more than ~78 degrees
    }
    return true;
  }

  double cost(int v, int u) const {
    Quadric q = quad_[v];
    q += quad_[u];
    const Vec3 xu = V_.row(u), xv = V_.row(v);
    return std::max(0.0, q.eval(xu)) + length_weight_ * (xu - xv).squaredNorm();
  }

  void push_edges(std::priority_queue<Candidate>& pq, int v) const {
    std::vector<int> nb;
    neighbours(v, nb);
    for (int w : nb) {
      pq.push({cost(v, w), v, w, version_[v], version_[w]});
      pq.push({cost(w, v), w, v, version_[w], version_[v]});
    }
  }

  void run_queue(bool geometric, EmbedStats& st) {
    std::priority_queue<Candidate> pq;
    std::vector<int> nb;
    for (int v = 0; v < V_.rows(); ++v) {
      if (!vert_alive_[v]) continue;
      neighbours(v, nb);
      for (int w : nb) pq.push({cost(v, w), v, w, version_[v], version_[w]});
    }
    while (!pq.empty() && alive_ > 4) {
      const Candidate c = pq.top();
      pq.pop();
      if (c.sv != version_[c.v] || c.su != version_[c.u]) continue;
      if (!legal(c.v, c.u, geometric)) continue;
      collapse(c.v, c.u);
      if (!geometric) st.forced_collapses++;
      push_edges(pq, c.u);
    }
  }

  void remove_from(std::vector<int>& list, int f) {
    auto it = std::find(list.begin(), list.end(), f);
    if (it != list.end()) list.erase(it);
  }

  void collapse(int v, int u) {
    Collapse c;
    c.v = v;
    c.u = u;
    int nr = 0;
    const std::vector<int> faces = vf_[v];
    for (int f : faces) {
      int slot_v = -1;
      bool has_u = false;
      for (int k = 0; k < 3; ++k) {
        if (F_(f, k) == v) slot_v = k;
        if (F_(f, k) == u) has_u = true;
      }
      if (has_u) {
        face_alive_[f] = 0;
        for (int k = 0; k < 3; ++k)
          if (F_(f, k) != v) remove_from(vf_[F_(f, k)], f);
        if (nr < 2) c.removed[nr] = f;
        ++nr;
      } else {
        F_(f, slot_v) = u;
        update_metric(f);
        vf_[u].push_back(f);
        c.modified.emplace_back(f, slot_v);
      }
    }
    vf_[v].clear();
    vert_alive_[v] = 0;
    --alive_;
    quad_[u] += quad_[v];
    ++version_[u];
    ++version_[v];
    collapses_.push_back(std::move(c));
  }

  /// Undo a collapse and place v inside the kernel of its star, next to u.
  void split(const Collapse& c) {
    const int v = c.v, u = c.u;
    for (const auto& [f, slot] : c.modified) {
      F_(f, slot) = v;
      update_metric(f);
      remove_from(vf_[u], f);
      vf_[v].push_back(f);
    }
    for (int f : c.removed) {
      face_alive_[f] = 1;
      for (int k = 0; k < 3; ++k)
        if (F_(f, k) != v) vf_[F_(f, k)].push_back(f);
      vf_[v].push_back(f);
    }
    vert_alive_[v] = 1;
    ++alive_;
    Vec3 q;
    if (!kernel_centroid(v, Vec3(U_.row(u)), q)) throw NumericalError("spherical embedding: the 1-ring of vertex " + std::to_string(v) + " has an empty kernel");
    U_.row(v) = q.transpose();
    step_[v] = 0;
    relax_vertex(v, 4);
    std::vector<int> nb;
    neighbours(v, nb);
    for (int w : nb)
      if (!fixed_[w]) relax_vertex(w, 1);
    relax_vertex(v, 2);
  }

  /// A point strictly inside the spherical kernel of v's star (the intersection of the hemispheres
  /// {p : det[x, y, p] > 0} over its ring edges), as the centroid of that convex region in the
  /// gnomonic projection at `c` (great circles project to lines, so the region is a polygon).
  bool kernel_centroid(int v, const Vec3& c, Vec3& out, bool require_finite = true) const {
    Vec3 e1 = std::abs(c.x()) < 0.9 ? Vec3::UnitX().cross(c) : Vec3::UnitY().cross(c);
    e1.normalize();
    const Vec3 e2 = c.cross(e1);
    constexpr double B = 2.0;  // the box |a|, |b| <= 2 (about 63 degrees from c)
    std::vector<Eigen::Vector2d> poly = {{-B, -B}, {B, -B}, {B, B}, {-B, B}}, next;
    for (int f : vf_[v]) {
      int k = 0;
      while (F_(f, k) != v) ++k;
      const Vec3 n = Vec3(U_.row(F_(f, (k + 1) % 3))).cross(Vec3(U_.row(F_(f, (k + 2) % 3))));
      const double al = n.dot(c), be = n.dot(e1), ga = n.dot(e2);
      next.clear();
      for (size_t i = 0; i < poly.size(); ++i) {
        const Eigen::Vector2d& P = poly[i];
        const Eigen::Vector2d& Q = poly[(i + 1) % poly.size()];
        const double sp = al + be * P.x() + ga * P.y(), sq = al + be * Q.x() + ga * Q.y();
        if (sp >= 0) next.push_back(P);
        if ((sp >= 0) != (sq >= 0)) next.push_back(P + (sp / (sp - sq)) * (Q - P));
      }
      poly.swap(next);
      if (poly.size() < 3) return false;
    }
    double area = 0;
    Eigen::Vector2d cen = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& P = poly[i];
      const Eigen::Vector2d& Q = poly[(i + 1) % poly.size()];
      const double w = P.x() * Q.y() - Q.x() * P.y();
      area += w;
      cen += w * (P + Q);
    }
    if (!(area > 0)) return false;
    cen /= 3 * area;
    out = (c + cen.x() * e1 + cen.y() * e2).normalized();
    return !require_finite || star_energy(v, out) < kInf;
  }
};

/// The mesh in a canonical pose, for the embedding's arithmetic only: centred on its vertex mean,
/// turned onto its principal axes (each axis signed so that the third moment along it is >= 0;
/// the frame may be a reflection), scaled to unit area and rounded to multiples of 2^-24.
/// The embedding depends only on the mesh's connectivity, its triangles' shapes and the
/// simplification's quadric costs, all invariant under similarity in exact arithmetic; in floating
/// point a scaled, moved or turned copy rounds every cost differently, which reorders near-equal
/// collapses and relaxation steps and ends in another (equally valid) embedding. In this pose
/// such copies give the same coordinates, bit for bit, unless a coordinate lies within rounding of
/// a multiple of 2^-24 or two principal moments nearly coincide (a frame then cannot be chosen
/// stably), so that a copy of a shape gets the same parameterisation. The rounding moves a
/// vertex by at most 2^-25 (3e-8) in a mesh of unit area (2e-5 of the edges of a million-face
/// mesh); start k rounds to multiples of (1 + 0.37 k) 2^-24 instead (at most 1.1e-7 for k = 7).
mesh::TriMesh canonical_pose(const mesh::TriMesh& m, int start) {
  mesh::TriMesh out = m;
  const Eigen::Index nv = m.V.rows();
  if (nv == 0) return out;
  const Eigen::RowVector3d c = m.V.colwise().mean();
  Points X = m.V.rowwise() - c;
  Eigen::Matrix3d C = X.transpose() * X;
  if (!C.allFinite()) return out;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Matrix3d E = es.eigenvectors();
  X = X * E;
  for (int k = 0; k < 3; ++k)
    if (X.col(k).array().cube().sum() < 0) X.col(k) = -X.col(k);
  double area = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 a = X.row(m.F(f, 0)), b = X.row(m.F(f, 1)), d = X.row(m.F(f, 2));
    area += 0.5 * (b - a).cross(d - a).norm();
  }
  if (!(area > 0) || !std::isfinite(area)) return out;
  // start k (EmbedOptions::start) rounds to another quantum: another roll of the same arithmetic.
  // Rounding is symmetric under a sign change of an axis, so a start is as well defined as the
  // pose itself even where an axis's sign is round-off (the third moment along the normal of a
  // mirror-symmetric mesh's plane of symmetry is 0); a turn of the pose would not be
  const double quantum = 0x1p-24 * (1.0 + 0.37 * start);
  const double s = 1.0 / std::sqrt(area);
  out.V = (X * s / quantum).array().round() * quantum;
  return out;
}

void check_sphere_topology(const mesh::TriMesh& m) {
  ATLAS_REQUIRE(m.F.rows() >= 4 && m.V.rows() >= 4, "spherical embedding: the mesh needs at least 4 vertices and 4 faces");
  ATLAS_REQUIRE(m.V.rows() - m.F.rows() / 2 == 2 && m.F.rows() % 2 == 0,
                "spherical embedding: Euler characteristic is not 2 (not a closed genus-0 mesh): V = " +
                    std::to_string(m.V.rows()) + ", F = " + std::to_string(m.F.rows()));
}

}  // namespace

Points embed_on_sphere(const mesh::TriMesh& mesh, const EmbedOptions& opts, EmbedStats* stats) {
  check_sphere_topology(mesh);
  EmbedStats st;
  st.vertices = static_cast<int>(mesh.V.rows());
  ATLAS_REQUIRE(opts.start >= 0 && opts.start <= EmbedOptions::kMaxStart,
                "spherical embedding: start must be 0.." + std::to_string(EmbedOptions::kMaxStart));
  Embedder e(canonical_pose(mesh, opts.start), opts.area_weight);
  for (int v : opts.landmarks)
    ATLAS_REQUIRE(v >= 0 && v < mesh.V.rows(), "spherical embedding: landmark vertex " + std::to_string(v) + " out of range");
  if (!opts.landmarks.empty()) e.protect(opts.landmarks, std::max(opts.landmark_level, static_cast<int>(opts.landmarks.size()) + 4));
  auto t0 = Clock::now();
  e.simplify(st);
  st.seconds_simplify = seconds_since(t0);
  st.base_vertices = 4;
  t0 = Clock::now();
  e.embed_base();
  const bool can_flow = !opts.landmarks.empty() && static_cast<bool>(opts.on_landmark_flow);
  // the fast path is the staged warp; should it fail, the refinement is run again from the base
  // (kept here) with the flow applied to the untangle_level level of the unconstrained embedding
  // and the faces it tips over untangled, then with the checked flow. On a mesh of fewer than
  // 2 x untangle_level vertices the checked flow goes first: there the untangling's level is (nearly)
  // the whole mesh, no refinement follows to relax it, and it distorts more (the permuted ellipsoid
  // of parameterise_shape_test, 642 vertices: mean |log area| 0.68 against the checked flow's 0.33;
  // on the CGAL meshes of 2.8k-38k vertices the untangling gave 0.25-0.33 against 0.31-0.44 or a
  // failure, docs/parameterisation.md).
  using Placement = Embedder::Placement;
  std::optional<Embedder> base;
  if (can_flow) base.emplace(e);
  auto restart = [&] {
    e = *base;
    st.sweeps = 0;
    st.flow_legs = st.flow_steps = st.flow_repairs = 0;
    st.seconds_flow = 0;
  };
  std::vector<Placement> order;
  if (!can_flow) order = {Placement::Staged};
  else if (opts.force_untangle) order = {Placement::Untangle};
  else if (opts.force_flow) order = {Placement::Flow};
  else if (mesh.V.rows() >= 2 * static_cast<Eigen::Index>(opts.untangle_level))
    order = {Placement::Staged, Placement::Untangle, Placement::Flow};
  else
    order = {Placement::Staged, Placement::Flow, Placement::Untangle};
  std::string failures;
  for (size_t i = 0; i < order.size(); ++i) {
    if (i > 0) restart();
    try {
      e.refine(opts, st, order[i]);
      failures.clear();
      break;
    } catch (const Embedder::PlacementFailed& pf) {
      failures += "the staged warp tips over " + std::to_string(pf.left) + " faces that could not be untangled";
    } catch (const NumericalError& err) {
      if (order[i] == Placement::Staged) throw;  // not a placement failure
      failures += std::string(failures.empty() ? "" : "; ") + err.what();
    }
    if (i + 1 == order.size())
      throw NumericalError("spherical embedding: the landmarks cannot be placed (" + failures + ")");
  }
  st.seconds_refine = seconds_since(t0);
  double area = 0;
  st.energy = e.total_energy(area) / area;
  if (stats) *stats = st;
  return e.embedding();
}

int relax_embedding(const mesh::TriMesh& mesh, Points& sphere, const std::vector<int>& fixed, int sweeps,
                    double area_weight) {
  check_sphere_topology(mesh);
  ATLAS_REQUIRE(sphere.rows() == mesh.V.rows(), "relax_embedding: embedding size does not match the mesh");
  Embedder e(mesh, area_weight);
  e.set_embedding(sphere);
  e.set_fixed(fixed);
  e.update_scale();
  EmbedStats st;
  const int moved = e.sweeps(sweeps, st);
  sphere = e.embedding();
  return moved;
}

int relax_towards(const mesh::TriMesh& mesh, Points& sphere, const std::vector<int>& fixed, int sweeps, double weight,
                  const std::function<bool(const Points&, Points&)>& update, double area_weight) {
  check_sphere_topology(mesh);
  ATLAS_REQUIRE(sphere.rows() == mesh.V.rows(), "relax_towards: embedding size does not match the mesh");
  ATLAS_REQUIRE(sweeps >= 0 && weight >= 0 && std::isfinite(weight), "relax_towards: bad sweeps or weight");
  ATLAS_REQUIRE(std::isfinite(area_weight) && area_weight >= 0, "relax_towards: bad area weight");
  for (int v : fixed)
    ATLAS_REQUIRE(v >= 0 && v < mesh.V.rows(), "relax_towards: fixed vertex " + std::to_string(v) + " out of range");
  Embedder e(mesh, area_weight);
  e.set_embedding(sphere);
  e.set_fixed(fixed);
  e.update_scale();
  EmbedStats st;
  const int run = e.pull_sweeps(sweeps, weight, update, st);
  sphere = e.embedding();
  return run;
}

int untangle_embedding(const mesh::TriMesh& mesh, Points& sphere, const std::vector<int>& fixed, int max_rounds) {
  check_sphere_topology(mesh);
  ATLAS_REQUIRE(sphere.rows() == mesh.V.rows(), "untangle_embedding: embedding size does not match the mesh");
  Embedder e(mesh, 1.0);
  e.set_embedding(sphere);
  e.set_fixed(fixed);
  const int left = e.untangle(max_rounds);
  sphere = e.embedding();
  return left;
}

double embedding_energy(const mesh::TriMesh& mesh, const Points& sphere, double area_weight) {
  Embedder e(mesh, area_weight);
  e.set_embedding(sphere);
  e.update_scale();
  double area = 0;
  const double en = e.total_energy(area);
  return en / area;
}

}  // namespace atlas::param

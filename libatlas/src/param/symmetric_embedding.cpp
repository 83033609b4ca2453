#include "atlas/param/symmetric_embedding.h"

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <sstream>
#include <cmath>
#include <iomanip>
#include <string>

#include "atlas/core/error.h"
#include "atlas/mesh/closest_point.h"
#include "atlas/param/sphere_untangle.h"
#include "atlas/param/spherical_embedding.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/sphere/landmark_layout.h"

namespace atlas::param {
namespace {

// Where each vertex's mirror partner lies: the face and barycentric coordinates of the closest
// point of the mesh to the vertex reflected by H (the reflection that best swaps the landmark pairs).
struct MirrorPartners {
  std::vector<int> face;
  std::vector<Vec3> bary;
  double mean_gap = 0;  // mean distance of a reflected vertex to the mesh
};

MirrorPartners mirror_partners(const mesh::TriMesh& mesh, const std::vector<int>& landmarks, const std::vector<int>& pi) {
  const Eigen::Index n = static_cast<Eigen::Index>(landmarks.size());
  const Eigen::Matrix3d D = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  Eigen::MatrixXd X(n, 3), Y(n, 3);  // landmarks, and their partners reflected in x
  for (Eigen::Index j = 0; j < n; ++j) {
    X.row(j) = mesh.V.row(landmarks[static_cast<size_t>(j)]);
    Y.row(j) = (D * mesh.V.row(landmarks[static_cast<size_t>(pi[static_cast<size_t>(j)])]).transpose()).transpose();
  }
  const Eigen::RowVector3d xm = X.colwise().mean(), ym = Y.colwise().mean();
  // Q = argmin over rotations of || (X - xm) - (Y - ym) Q^T ||: H(p) = Q (D p - ym) + xm. The same
  // rotation as qmap::optimal_rotation, whose sum of outer products rounds differently: the
  // partner map, and through it the TOSCA scores in docs/statistics.md, move by percents with
  // such round-off, so this keeps the product it was measured with
  const Eigen::Matrix3d M = (X.rowwise() - xm).transpose() * (Y.rowwise() - ym);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  const Eigen::Matrix3d Q = svd.matrixU() * S * svd.matrixV().transpose();
  const mesh::ClosestPoint cp(mesh);
  MirrorPartners p;
  const Eigen::Index nv = mesh.V.rows();
  p.face.resize(static_cast<size_t>(nv));
  p.bary.resize(static_cast<size_t>(nv));
  double gap = 0;
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Vec3 h = Q * (D * mesh.V.row(v).transpose() - ym.transpose()) + xm.transpose();
    const mesh::SurfacePoint sp = cp.query(h);
    p.face[static_cast<size_t>(v)] = sp.face;
    p.bary[static_cast<size_t>(v)] = sp.bary;
    gap += sp.distance;
  }
  p.mean_gap = gap / static_cast<double>(nv);
  return p;
}

}  // namespace

void check_symmetrize_options(const SymmetrizeOptions& o) {
  auto bad = [](const std::string& what, double v) {
    std::ostringstream m;
    m << "symmetric embedding: " << what << ", not " << std::setprecision(12) << v;  // counts in full
    throw InvalidArgument(m.str());
  };
  if (!(o.first_step > 0 && o.first_step <= 0.5)) bad("first_step must be in (0, 1/2]", o.first_step);
  if (!(o.min_step > 0)) bad("min_step must be positive", o.min_step);
  if (o.max_steps < 0) bad("max_steps must not be negative", o.max_steps);
  if (!(o.tolerance >= 0)) bad("tolerance must be a number, 0 or more", o.tolerance);
  if (o.untangle_rings < 1) bad("untangle_rings must be at least 1", o.untangle_rings);
  if (o.untangle_iterations < 1) bad("untangle_iterations must be at least 1", o.untangle_iterations);
  if (o.total_untangle_iterations < 0 || o.total_untangle_iterations > kMaxUntangleBudget)
    bad("the untangling budget (total_untangle_iterations) must be 0 to " + std::to_string(kMaxUntangleBudget),
        o.total_untangle_iterations);
  if (!(o.max_mirror_gap >= 0)) bad("max_mirror_gap must be a number, 0 or more", o.max_mirror_gap);
  if (o.pull_sweeps < 0 || o.pull_sweeps > kMaxPullSweeps)
    bad("pull_sweeps must be 0 to " + std::to_string(kMaxPullSweeps), o.pull_sweeps);
  if (!(o.pull_weight >= 0 && std::isfinite(o.pull_weight))) bad("pull_weight must be finite, 0 or more", o.pull_weight);
  if (o.pull_window < 1) bad("pull_window must be at least 1", o.pull_window);
  if (!(o.pull_gain >= 0 && o.pull_gain < 1)) bad("pull_gain must be in [0, 1)", o.pull_gain);
  if (!(o.pull_max_mirror_gap >= 0)) bad("pull_max_mirror_gap must be a number, 0 or more", o.pull_max_mirror_gap);
  if (!(o.area_weight >= 0 && std::isfinite(o.area_weight))) bad("area_weight must be finite, 0 or more", o.area_weight);
}

SymmetrizeResult symmetrise_embedding(const mesh::TriMesh& mesh, const Points& embedding, const std::vector<int>& landmarks,
                                      const std::vector<std::pair<int, int>>& pairs, const Points& targets,
                                      const SymmetrizeOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index nv = mesh.V.rows();
  const int n = static_cast<int>(landmarks.size());
  ATLAS_REQUIRE(nv > 0 && mesh.F.rows() > 0, "symmetrise_embedding: empty mesh");
  ATLAS_REQUIRE(embedding.rows() == nv, "symmetrise_embedding: the embedding has " + std::to_string(embedding.rows()) +
                                            " rows for " + std::to_string(nv) + " vertices");
  ATLAS_REQUIRE(targets.rows() == n, "symmetrise_embedding: " + std::to_string(targets.rows()) + " targets for " +
                                         std::to_string(n) + " landmarks");
  ATLAS_REQUIRE(!pairs.empty(), "symmetrise_embedding: needs at least one left/right pair");
  check_symmetrize_options(opts);
  for (int v : landmarks)
    ATLAS_REQUIRE(v >= 0 && v < nv, "symmetrise_embedding: landmark vertex " + std::to_string(v) + " out of range");
  const std::vector<int> pi = sphere::mirror_permutation(n, pairs);  // InvalidArgument for bad pairs
  ATLAS_REQUIRE(sphere::is_mirror_symmetric(targets, pairs), "symmetrise_embedding: the landmark layout is not mirror-symmetric");
  ATLAS_REQUIRE(tipped_faces(mesh.F, embedding) == 0, "symmetrise_embedding: the input embedding has tipped-over faces");

  const MirrorPartners mp = mirror_partners(mesh, landmarks, pi);
  SymmetrizeResult r;
  r.mirror_gap = mp.mean_gap / (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  // the symmetric target of every vertex, and the mean chord to it
  auto mirrored = [&](const Points& U, Points& target) {
    double chord = 0;
    for (Eigen::Index v = 0; v < nv; ++v) {
      Vec3 m = Vec3::Zero();
      const int f = mp.face[static_cast<size_t>(v)];
      for (int c = 0; c < 3; ++c) m += mp.bary[static_cast<size_t>(v)][c] * U.row(mesh.F(f, c)).transpose();
      const Vec3 s = sphere::mirror(Vec3(m.normalized()));
      target.row(v) = s.transpose();
      chord += (s - U.row(v).transpose()).norm();
    }
    return chord / static_cast<double>(nv);
  };
  Points target(nv, 3);
  if (!(r.mirror_gap <= opts.max_mirror_gap)) {  // the reflection does not map the mesh onto itself
    r.skipped = true;
    r.asymmetry_before = r.asymmetry_after = r.asymmetry_pulled = mirrored(embedding, target);
    r.converged = r.asymmetry_after <= opts.tolerance;
    r.embedding = embedding;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }
  Points U0 = embedding;
  for (int j = 0; j < n; ++j) U0.row(landmarks[static_cast<size_t>(j)]) = targets.row(j);
  r.asymmetry_before = r.asymmetry_pulled = mirrored(U0, target);
  UntangleOptions uo;
  uo.shapes = UntangleOptions::Shapes::Uniform;
  uo.rings = opts.untangle_rings;
  uo.max_iterations = opts.untangle_iterations;
  // the steps from an embedding, with their own untangling budget
  struct Path {
    Points U;
    double chord = 0;
    int steps = 0, rejected = 0, untangle = 0;
  };
  auto run_steps = [&](Points U) {
    Path p;
    p.chord = mirrored(U, target);
    double t = opts.first_step;
    for (int k = 0; k < opts.max_steps && p.chord > opts.tolerance; ++k) {
      if (p.untangle >= opts.total_untangle_iterations) break;
      Points S = U + t * (target - U);
      S.rowwise().normalize();
      for (int j = 0; j < n; ++j) S.row(landmarks[static_cast<size_t>(j)]) = targets.row(j);
      const int tipped = tipped_faces(mesh.F, S);
      UntangleStats us;
      if (tipped > 0) {
        us = untangle_on_sphere(mesh.F, S, landmarks, U, uo);
        p.untangle += us.iterations;
      }
      if (tipped > 0 && us.flipped_after > 0) {
        ++p.rejected;
        t /= 2;
        if (t < opts.min_step) break;
        continue;
      }
      U = std::move(S);
      ++p.steps;
      t = std::min(0.5, t * (tipped == 0 ? 1.5 : 1.2));
      p.chord = mirrored(U, target);
    }
    p.U = std::move(U);
    return p;
  };
  Path best = run_steps(U0);
  int untangled = best.untangle;
  if (best.chord > opts.tolerance && opts.pull_sweeps > 0 && r.mirror_gap <= opts.pull_max_mirror_gap) {
    // the steps stopped short: again from the pull, relaxation sweeps that also draw every vertex
    // towards its mirror target (no face ever tips over on the way), and the shorter chord is kept
    Points U = std::move(U0);
    std::vector<double> chord;
    auto update = [&](const Points& cur, Points& tgt) {
      chord.push_back(mirrored(cur, tgt));
      const size_t k = chord.size();
      if (chord.back() <= opts.tolerance) return false;
      return !(k > static_cast<size_t>(opts.pull_window) &&
               chord.back() > (1.0 - opts.pull_gain) * chord[k - 1 - static_cast<size_t>(opts.pull_window)]);
    };
    r.pull_sweeps = relax_towards(mesh, U, landmarks, opts.pull_sweeps, opts.pull_weight, update, opts.area_weight);
    r.asymmetry_pulled = mirrored(U, target);
    Path p = run_steps(std::move(U));
    untangled += p.untangle;
    if (p.chord < best.chord) {
      best = std::move(p);
      r.pulled = true;
    }
  }
  r.asymmetry_after = best.chord;
  r.steps = best.steps;
  r.rejected = best.rejected;
  r.untangle_iterations = untangled;
  Points U = std::move(best.U);
  r.converged = r.asymmetry_after <= opts.tolerance;
  r.embedding = std::move(U);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace atlas::param

#include "atlas/param/parameterise_shape.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <cmath>
#include <exception>
#include <optional>
#include <vector>
#include <numbers>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/landmark_warp.h"

namespace atlas::param {
namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Penalty of landmark directions within 60 degrees of a pole (the layout keeps 30 degrees from them).
double pole_penalty(const Rotation& Q, const Points& dirs) {
  double pen = 0;
  for (Eigen::Index k = 0; k < dirs.rows(); ++k) {
    const double z = std::abs((Q * dirs.row(k).transpose()).z());
    pen += std::pow(std::max(0.0, z - 0.5), 2);  // |z| > cos(60 deg)
  }
  return pen;
}

// A rotation that puts the landmarks' plane of symmetry on y = 0 (so that sphere::mirror swaps
// the pairs) and keeps them away from the poles. The plane's normal n maximises
// sum_pairs (n . (d_a - d_b))^2 - sum_unpaired (n . d_u)^2: the pairs' chords along n, the unpaired
// landmarks on the plane; it is the top eigenvector of the 3 x 3 matrix of that quadratic form.
// Then the best of 72 turns (5 degrees apart) about the y axis, which keep the plane, by the pole
// penalty. Deterministic (a fixed set of candidates, the first best kept).
// The eigenvector's sign is chosen so that the first landmark of each pair lies on the y > 0 side.
Rotation symmetric_frame(const Points& dirs, const std::vector<std::pair<int, int>>& pairs) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  std::vector<char> paired(static_cast<size_t>(dirs.rows()), 0);
  for (auto [a, b] : pairs) {
    const Vec3 c = (dirs.row(a) - dirs.row(b)).transpose();
    M += c * c.transpose();
    paired[static_cast<size_t>(a)] = paired[static_cast<size_t>(b)] = 1;
  }
  for (Eigen::Index k = 0; k < dirs.rows(); ++k)
    if (!paired[static_cast<size_t>(k)]) M -= dirs.row(k).transpose() * dirs.row(k);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  Vec3 n = es.eigenvectors().col(2).normalized();
  // the sign: the first landmark of each pair on the y > 0 side, where the symmetrised layout puts
  // it (sphere::layout_from_positions); the other sign would send every landmark across the plane
  double side = 0;
  for (auto [a, b] : pairs) side += n.dot((dirs.row(a) - dirs.row(b)).transpose());
  if (side < 0) n = -n;
  const Rotation R0 = Eigen::Quaterniond::FromTwoVectors(n, Vec3::UnitY()).toRotationMatrix();
  Rotation best_R = R0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 72; ++k) {
    const Rotation Q = Eigen::AngleAxisd(k * std::numbers::pi / 36, Vec3::UnitY()).toRotationMatrix() * R0;
    const double pen = pole_penalty(Q, dirs);
    if (pen < best - 1e-15) {
      best = pen;
      best_R = Q;
    }
  }
  return best_R;
}

}  // namespace

namespace {

// One start of parameterise_shape: the embedding from start `turn` (EmbedOptions::start), with
// the landmarks on their targets (no resampling yet: that is done once, for the start kept).
ParamResult embed_once(const mesh::TriMesh& mesh, const std::vector<int>& landmarks,
                              const std::optional<Points>& targets, const sphere::Grid& grid,
                              const ParamOptions& opts, int turn) {
  const int n = static_cast<int>(landmarks.size());
  for (int k = 0; k < n; ++k)
    ATLAS_REQUIRE(landmarks[k] >= 0 && landmarks[k] < mesh.V.rows(),
                  "parameterise_shape: landmark " + std::to_string(k + 1) + " is vertex " +
                      std::to_string(landmarks[k]) + ", out of range for " + std::to_string(mesh.V.rows()) + " vertices");
  if (targets) {
    ATLAS_REQUIRE(targets->rows() == n, "parameterise_shape: " + std::to_string(targets->rows()) +
                                            " landmark targets for " + std::to_string(n) + " landmarks");
    for (int k = 0; k < n; ++k)
      ATLAS_REQUIRE(std::abs(targets->row(k).norm() - 1) < 1e-9, "parameterise_shape: landmark targets must be unit vectors");
  }
  // distinct landmarks: any two distinct sets of points can be matched, coincident ones cannot
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      ATLAS_REQUIRE(landmarks[a] != landmarks[b], "parameterise_shape: landmarks " + std::to_string(a + 1) + " and " +
                                                      std::to_string(b + 1) + " are the same vertex (" +
                                                      std::to_string(landmarks[a]) + "); landmarks must be distinct");
      if (targets)
        ATLAS_REQUIRE((targets->row(a) - targets->row(b)).norm() > 1e-9,
                      "parameterise_shape: the targets of landmarks " + std::to_string(a + 1) + " and " +
                          std::to_string(b + 1) + " coincide; targets must be distinct");
    }
  for (auto [a, b] : opts.mirror_pairs)
    ATLAS_REQUIRE(a >= 0 && b >= 0 && a < n && b < n && a != b,
                  "parameterise_shape: a mirror pair names a landmark out of range (or one twice)");
  const ThreadBudget budget;
  ParamResult r;
  r.area_weight = opts.embed.area_weight;
  auto t0 = Clock::now();
  EmbedOptions eo = opts.embed;
  eo.landmarks = landmarks;
  eo.start = turn;
  double seconds_landmarks = 0;
  // landmark positions after the rotation, where the stages start; it must outlive the callback
  // below, which embed_on_sphere calls
  Points start;
  if (n > 0) {
    // the frame: a rotation of the embedding (and the layout, for the first shape of a
    // collection); returns the rotated landmark directions
    auto frame = [&](Points& u) -> Points {
      Points dirs(n, 3);
      for (int k = 0; k < n; ++k) dirs.row(k) = u.row(landmarks[k]);
      {
        Rotation R = Rotation::Identity();
        if (targets) {
          r.targets = *targets;
          R = qmap::optimal_rotation(r.targets, dirs);  // brings the landmarks closest to their targets
        } else if (!opts.mirror_pairs.empty()) {
          // a mirror-symmetric layout: the landmarks' plane of symmetry onto y = 0 first
          R = symmetric_frame(dirs, opts.mirror_pairs);
        } else {
          // turn the landmarks away from the poles (the layout keeps 30 degrees from them),
          // choosing among the icosahedral rotations, then snap them to coarse-grid nodes
          double best = std::numeric_limits<double>::infinity();
          for (const Rotation& Q : sphere::icosahedral_rotations()) {
            const double pen = pole_penalty(Q, dirs);
            if (pen < best - 1e-15) {
              best = pen;
              R = Q;
            }
          }
        }
        if (!targets) {
          // the layout from the turned landmarks; then the same rotation as every later shape of
          // the collection takes (onto the layout), so that a copy of this shape added later is
          // parameterised exactly as this one is
          r.targets = sphere::layout_from_positions(grid, qmap::rotate(R, dirs), opts.mirror_pairs);
          R = qmap::optimal_rotation(r.targets, dirs);
        }
        u = qmap::rotate(R, u);
        dirs = qmap::rotate(R, dirs);
        start = dirs;
      }
      return dirs;
    };
    // moves the landmarks of the coarse embedding onto the targets: a rotation, then the kernel warp
    // (frame is copied into the callbacks: they run in embed_on_sphere, after this block ends)
    eo.on_landmark_level = [&, frame](Points& u, double t_from, double t_to) {
      const auto t1 = Clock::now();
      Points dirs(n, 3);
      for (int k = 0; k < n; ++k) dirs.row(k) = u.row(landmarks[k]);
      if (t_from == 0.0) dirs = frame(u);
      // this stage's goal: a further part of the great circle from start to target
      Points to(n, 3);
      const double t = t_to;
      for (int k = 0; k < n; ++k) {
        const Vec3 a = start.row(k), b = r.targets.row(k);
        const double ang = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
        const Vec3 m = ang < 1e-12 || t_to >= 1.0 ? b : Vec3((std::sin((1 - t) * ang) * a + std::sin(t * ang) * b) / std::sin(ang));
        to.row(k) = m.normalized().transpose();
      }
      sphere::WarpOptions wo;
      wo.steps = 4;
      u = sphere::landmark_warp(u, dirs, to, wo);
      for (int k = 0; k < n; ++k) u.row(landmarks[k]) = to.row(k);
      r.warp_steps += wo.steps;
      if (t_from == 0.0) r.max_landmark_move = (start - r.targets).rowwise().norm().maxCoeff();
      seconds_landmarks += since(t1);
    };
    // the robust path when the staged warp fails: the frame on the full embedding, then the
    // landmark flow (param/spherical_embedding.h)
    if (opts.landmark_flow) eo.on_landmark_flow = [&, frame](Points& u) -> Points {
      frame(u);
      r.max_landmark_move = (start - r.targets).rowwise().norm().maxCoeff();
      return r.targets;
    };
  }
  r.embedding = embed_on_sphere(mesh, eo, &r.embed_stats);
  seconds_landmarks += r.embed_stats.seconds_flow;
  r.seconds_embed = since(t0) - seconds_landmarks;
  r.seconds_landmarks = seconds_landmarks;
  for (int k = 0; k < n; ++k)
    r.landmark_error = std::max(r.landmark_error, (r.embedding.row(landmarks[k]) - r.targets.row(k)).norm());
  return r;
}

}  // namespace

ParamResult parameterise_shape(const mesh::TriMesh& mesh, const std::vector<int>& landmarks,
                               const std::optional<Points>& targets, const sphere::Grid& grid,
                               const ParamOptions& opts) {
  const int starts = opts.embedding_starts;
  ATLAS_REQUIRE(starts >= 1 && starts <= EmbedOptions::kMaxStart + 1,
                "parameterise_shape: embedding_starts must be 1.." + std::to_string(EmbedOptions::kMaxStart + 1) +
                    " (got " + std::to_string(starts) + ")");
  ATLAS_REQUIRE(starts == 1 || opts.embed.start == 0,
                "parameterise_shape: embed.start is used only with embedding_starts = 1 (several starts are 0 .. n-1)");
  // one start: the start asked for; several: starts 0 .. starts-1, side by side (each start is
  // a deterministic computation of its own and the choice goes by start order, so the result does
  // not depend on the thread count). A start that fails (its landmark warp, say) is left out; only
  // when every start fails is that an error (the first start's)
  const int first = starts == 1 ? opts.embed.start : 0;
  const auto t_starts = Clock::now();  // the starts' wall time is the embedding's (they run side by side)
  // the starts onto `tg` (none: each chooses its own layout); `have`: a start already made so
  auto best_start = [&](const std::optional<Points>& tg, std::optional<ParamResult> have) -> ParamResult {
    std::vector<std::optional<ParamResult>> runs(static_cast<size_t>(starts));
    std::vector<std::exception_ptr> errors(static_cast<size_t>(starts));
    std::vector<char> fatal(static_cast<size_t>(starts), 0);
    const int done = have ? have->start - first : -1;
    if (have) runs[static_cast<size_t>(done)] = std::move(have);
    {
      const ThreadBudget budget;
      const int threads = std::min(budget.threads(), starts - (done >= 0));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1)
      for (int k = 0; k < starts; ++k) {
        if (k == done) continue;
        try {
          auto& r = runs[static_cast<size_t>(k)];
          r = embed_once(mesh, landmarks, tg, grid, opts, first + k);
          r->start = first + k;
        } catch (const Error&) {  // this start failed: left out
          errors[static_cast<size_t>(k)] = std::current_exception();
        } catch (...) {  // anything else (out of memory): not a start's failure, rethrown below
          errors[static_cast<size_t>(k)] = std::current_exception();
          fatal[static_cast<size_t>(k)] = 1;
        }
      }
    }
    for (int k = 0; k < starts; ++k)
      if (fatal[static_cast<size_t>(k)]) std::rethrow_exception(errors[static_cast<size_t>(k)]);
    int kept = -1;
    for (int k = 0; k < starts; ++k) {
      const auto& r = runs[static_cast<size_t>(k)];
      if (!r) continue;
      if (kept < 0 || r->embed_stats.energy < runs[static_cast<size_t>(kept)]->embed_stats.energy) kept = k;
    }
    if (kept < 0) std::rethrow_exception(errors[0]);
    return std::move(*runs[static_cast<size_t>(kept)]);
  };
  ParamResult best = best_start(targets, std::nullopt);
  if (!targets && !landmarks.empty() && starts > 1) {
    // The first shape of a collection: its best start's layout becomes the collection's, and the
    // starts are then run onto that layout, as a later shape (a copy of this one) would be: the
    // start that chose the layout gives the same result onto it (the frame takes the same
    // rotation either way), but another start may then have the lower energy. So a copy added
    // later is parameterised exactly as this shape is. Cost: starts - 1 more embeddings, once.
    const Points layout = best.targets;
    best = best_start(layout, std::move(best));
  }
  best.seconds_embed = since(t_starts) - best.seconds_landmarks;
  best.embedding_starts = starts;

  auto t0 = Clock::now();
  const SphericalMesh sm(mesh, best.embedding);
  best.samples = sm.resample(grid);
  best.seconds_resample = since(t0);
  t0 = Clock::now();
  best.distortion = area_distortion(mesh, best.embedding);
  if (opts.fidelity) best.fidelity = resampling_fidelity(sm, grid, best.samples);
  best.seconds_quality = since(t0);
  return best;
}

std::map<std::string, double> quality_figures(const ParamResult& r) {
  std::map<std::string, double> q;
  q["param_flipped_faces"] = r.distortion.flipped;
  q["param_log_area_mean_abs"] = r.distortion.mean_abs_log;
  q["param_log_area_p5"] = r.distortion.p5;
  q["param_log_area_p50"] = r.distortion.p50;
  q["param_log_area_p95"] = r.distortion.p95;
  q["param_fidelity_grid_to_mesh_mean"] = r.fidelity.grid_to_mesh_mean;
  q["param_fidelity_grid_to_mesh_p95"] = r.fidelity.grid_to_mesh_p95;
  q["param_fidelity_mesh_to_grid_mean"] = r.fidelity.mesh_to_grid_mean;
  q["param_fidelity_mesh_to_grid_p95"] = r.fidelity.mesh_to_grid_p95;
  q["param_landmark_error"] = r.landmark_error;
  q["param_warp_steps"] = r.warp_steps;
  q["param_seconds"] = r.seconds_embed + r.seconds_landmarks + r.seconds_resample;
  q["param_area_weight"] = r.area_weight;
  if (r.embedding_starts > 1) {  // only then: the figures of one start stay as they were
    q["param_embedding_starts"] = r.embedding_starts;
    q["param_embedding_start"] = r.start;
  }
  return q;
}

}  // namespace atlas::param

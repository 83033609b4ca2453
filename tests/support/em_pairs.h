#pragma once
// The elasticMetrics real pairs (../shared/data/elasticMetrics_50x99) with the hand-picked
// landmarks recorded in datasets/landmarks/elasticMetrics: loading, resampling to our grid,
// normalisation, and the landmark set-up shared by the tests and the benchmark.
#include <string>
#include <vector>

#include "atlas/core/file_util.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/landmark_warp.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/shape_space/pre_shape.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::test {

struct EmShape {
  std::string name;
  Points f;            // normalised, on the grid
  Points lm_dirs;      // landmark directions on S^2 (n x 3)
  std::vector<std::string> lm_names;
};

inline EmShape load_em(const std::string& data_dir, const std::string& repo_dir, const std::string& name,
                       const sphere::Grid& grid) {
  EmShape s;
  s.name = name;
  const sphere::PoleGrid pg = sphere::read_pole_grid(data_dir + "/elasticMetrics_50x99/" + name + "_50_99.txt");
  s.f = qmap::normalise(grid, sphere::resample_pole_grid(pg, grid));
  const auto entries = landmarks::parse_landmarks(read_file(repo_dir + "/datasets/landmarks/elasticMetrics/" + name + ".txt"), name).entries;
  s.lm_dirs.resize(static_cast<Eigen::Index>(entries.size()), 3);
  for (size_t k = 0; k < entries.size(); ++k) {
    s.lm_dirs.row(k) = pg.direction(static_cast<int>(*entries[k].index)).transpose();
    s.lm_names.push_back(entries[k].name);
  }
  return s;
}

inline std::vector<std::pair<int, int>> em_pairs(const EmShape& s) {
  std::vector<std::pair<int, int>> p;
  auto find = [&](const std::string& n) {
    for (size_t k = 0; k < s.lm_names.size(); ++k)
      if (s.lm_names[k] == n) return static_cast<int>(k);
    return -1;
  };
  for (auto [a, b] : {std::pair{"front_left_foot", "front_right_foot"}, {"hind_left_foot", "hind_right_foot"}})
    if (find(a) >= 0 && find(b) >= 0) p.emplace_back(find(a), find(b));
  return p;
}

struct EmRun {
  double before = 0;  // E at the identity re-parameterisation with the optimal rotation
  registration::RegistrationResult result;
};

// Energy with gamma = identity and the Procrustes rotation (what "before registration" means).
inline double energy_before(const sphere::Grid& g, const Points& f1, const Points& f2) {
  return registration::rigid_energy(g, f1, f2);
}

inline EmRun register_unconstrained(const sphere::Grid& g, const EmShape& a, const EmShape& b,
                                    const registration::RegistrationOptions& o = {}) {
  EmRun r;
  r.before = energy_before(g, a.f, b.f);
  const sphere::GridSurfaceSource src(g, b.f);
  r.result = registration::register_surfaces(g, a.f, src, Points(), Points(), o);
  return r;
}

// With landmarks: a standard layout from a's landmark directions; both surfaces are brought to it
// by the landmark warp (shape_space::warp_to_layout, the one pre-warp of the pipeline).
inline EmRun register_landmarks(const sphere::Grid& g, const EmShape& a, const EmShape& b,
                                const registration::RegistrationOptions& o = {}) {
  const auto grid = std::make_shared<const sphere::Grid>(g);
  const Points S = sphere::layout_from_positions(g, a.lm_dirs);
  const shape_space::PreShape pa = shape_space::warp_to_layout(grid, a.f, a.lm_dirs, S);
  const shape_space::PreShape pb = shape_space::warp_to_layout(grid, b.f, b.lm_dirs, S);
  EmRun r;
  r.before = energy_before(g, a.f, b.f);
  r.result = registration::register_surfaces(g, pa.surface(), pb.source(), S, Points(), o);
  return r;
}

}  // namespace atlas::test

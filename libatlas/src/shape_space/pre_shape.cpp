#include "atlas/shape_space/pre_shape.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "atlas/core/error.h"
#include "atlas/sphere/landmark_layout.h"

namespace atlas::shape_space {

PreShape::PreShape(std::shared_ptr<const sphere::Grid> grid, Points f, Points landmarks,
                   std::shared_ptr<const sphere::SurfaceSource> source) {
  ATLAS_REQUIRE(grid != nullptr, "PreShape: no grid");
  ATLAS_REQUIRE(f.rows() == grid->size(), "PreShape: the surface has " + std::to_string(f.rows()) +
                                              " rows, the grid has " + std::to_string(grid->size()) + " nodes");
  if (!f.allFinite()) throw NumericalError("PreShape: the surface has non-finite values");
  const Vec3 c = qmap::centroid(*grid, f);
  const double area = qmap::surface_area(*grid, f);
  if (!(c.norm() <= kTolerance) || !(std::abs(area - 1.0) <= kTolerance))
  {
    char what[160];
    std::snprintf(what, sizeof what, "(centroid %.3g from 0, area 1 %+.3g; the tolerance is %.0e)", c.norm(), area - 1.0, kTolerance);
    throw NumericalError(std::string("PreShape: the surface is not normalised ") + what + "; use PreShape::normalised");
  }
  auto s = std::make_shared<State>();
  s->nodes = sphere::node_indices(*grid, landmarks);  // throws unless unit vectors at nodes
  for (Eigen::Index k = 0; k < landmarks.rows(); ++k)
    ATLAS_REQUIRE(std::abs(landmarks.row(k).norm() - 1.0) < 1e-12, "PreShape: landmark positions must be unit vectors");
  s->q = qmap::q_map(*grid, f);
  s->source = source ? std::move(source) : std::make_shared<sphere::GridSurfaceSource>(*grid, f);
  s->grid = std::move(grid);
  s->f = std::move(f);
  s->landmarks = std::move(landmarks);
  s_ = std::move(s);
}

PreShape::PreShape(const sphere::Grid& grid, Points f, Points landmarks, std::shared_ptr<const sphere::SurfaceSource> source)
    : PreShape(std::make_shared<const sphere::Grid>(grid), std::move(f), std::move(landmarks), std::move(source)) {}

PreShape PreShape::normalised(std::shared_ptr<const sphere::Grid> grid, const Points& f, Points landmarks,
                              qmap::Normalisation* info) {
  ATLAS_REQUIRE(grid != nullptr, "PreShape: no grid");
  Points n = qmap::normalise(*grid, f, info);
  return PreShape(std::move(grid), std::move(n), std::move(landmarks));
}

PreShape PreShape::normalised(const sphere::Grid& grid, const Points& f, Points landmarks, qmap::Normalisation* info) {
  return normalised(std::make_shared<const sphere::Grid>(grid), f, std::move(landmarks), info);
}

PreShape PreShape::with_source(std::shared_ptr<const sphere::SurfaceSource> source) const {
  ATLAS_REQUIRE(source != nullptr, "PreShape::with_source: no source");
  auto s = std::make_shared<State>();
  s->grid = s_->grid;
  s->f = s_->f;
  s->q = s_->q;
  s->landmarks = s_->landmarks;
  s->nodes = s_->nodes;
  s->source = std::move(source);
  return PreShape(std::move(s));
}

PreShape warp_to_layout(std::shared_ptr<const sphere::Grid> grid, const Points& f, const Points& landmark_dirs,
                        const Points& standard, sphere::WarpResult* warp) {
  ATLAS_REQUIRE(grid != nullptr, "warp_to_layout: no grid");
  ATLAS_REQUIRE(landmark_dirs.rows() == standard.rows(), "warp_to_layout: landmark directions and standard positions differ in count");
  const sphere::WarpResult w = sphere::warp_grid_map(*grid, standard, landmark_dirs);
  if (w.min_jacobian <= 0)
    throw NumericalError("the landmark warp folds even with " + std::to_string(w.steps) +
                         " steps: these landmarks cannot be moved onto the standard layout without tearing");
  if (warp) *warp = w;
  const Points moved = sphere::GridSurfaceSource(*grid, f).evaluate(w.points);
  return PreShape::normalised(std::move(grid), moved, standard);
}

}  // namespace atlas::shape_space

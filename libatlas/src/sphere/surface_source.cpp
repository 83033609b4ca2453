#include "atlas/sphere/surface_source.h"

#include "atlas/core/error.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::sphere {

GridSurfaceSource::GridSurfaceSource(const Grid& grid, Points f) : grid_(grid), f_(std::move(f)) {
  ATLAS_REQUIRE(f_.rows() == grid_.size(), "GridSurfaceSource: surface does not match its grid");
  if (!f_.allFinite()) throw NumericalError("GridSurfaceSource: the surface has non-finite values");
}

Points GridSurfaceSource::evaluate(const Points& s) const { return interpolate(grid_, f_, s); }

}  // namespace atlas::sphere

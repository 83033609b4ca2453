#pragma once
/// A surface f: S^2 -> R^3 that can be evaluated anywhere on the sphere. Registration reads the
/// surface it re-parameterises through this interface at every step, so the original source is
/// resampled at the cumulative map gamma, never an already resampled grid. Implementations here:
/// a grid surface (bilinear interpolation) and a closed-form function; param::SphericalMesh (a
/// mesh through its spherical embedding) is one too.
#include <functional>

#include "atlas/sphere/grid.h"

namespace atlas::sphere {

class SurfaceSource {
 public:
  virtual ~SurfaceSource() = default;
  /// f at unit points s (#P x 3) -> #P x 3 surface points. Must be thread-safe.
  virtual Points evaluate(const Points& s) const = 0;
};

/// A surface given on a sphere::Grid, evaluated by bilinear interpolation (sphere/grid_ops.h).
class GridSurfaceSource final : public SurfaceSource {
 public:
  /// @throws InvalidArgument (size mismatch), NumericalError (non-finite values).
  GridSurfaceSource(const Grid& grid, Points f);
  Points evaluate(const Points& s) const override;
  const Grid& grid() const { return grid_; }
  const Points& values() const { return f_; }

 private:
  Grid grid_;
  Points f_;
};

/// A surface given in closed form (synthetic shapes): exact evaluation, no resampling error.
class FunctionSource final : public SurfaceSource {
 public:
  explicit FunctionSource(std::function<Points(const Points&)> fn) : fn_(std::move(fn)) {}
  Points evaluate(const Points& s) const override { return fn_(s); }

 private:
  std::function<Points(const Points&)> fn_;
};

}  // namespace atlas::sphere

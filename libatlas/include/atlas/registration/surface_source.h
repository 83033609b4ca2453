#pragma once
/// Where registration reads the surface being re-parameterised: every evaluation resamples the
/// original source at the cumulative map gamma, never an already resampled grid.
#include <functional>
#include <memory>

#include "atlas/param/spherical_mesh.h"
#include "atlas/sphere/grid.h"

namespace atlas::registration {

class SurfaceSource {
 public:
  virtual ~SurfaceSource() = default;
  /// f at unit points s (#P x 3) -> #P x 3 surface points. Must be thread-safe.
  virtual Points evaluate(const Points& s) const = 0;
};

/// A surface given on a sphere::Grid, evaluated by bilinear interpolation (sphere/grid_ops.h).
class GridSurfaceSource final : public SurfaceSource {
 public:
  GridSurfaceSource(const sphere::Grid& grid, Points f);
  Points evaluate(const Points& s) const override;
  const sphere::Grid& grid() const { return grid_; }
  const Points& values() const { return f_; }

 private:
  sphere::Grid grid_;
  Points f_;
};

/// A triangle mesh through its spherical embedding (param/spherical_mesh.h): barycentric
/// interpolation of the original vertices, so no already-resampled grid is ever resampled.
class MeshSurfaceSource final : public SurfaceSource {
 public:
  explicit MeshSurfaceSource(const param::SphericalMesh& m) : m_(m) {}
  Points evaluate(const Points& s) const override { return m_.evaluate(s); }

 private:
  const param::SphericalMesh& m_;
};

/// A surface given in closed form (synthetic shapes): exact evaluation, no resampling error.
class FunctionSource final : public SurfaceSource {
 public:
  explicit FunctionSource(std::function<Points(const Points&)> fn) : fn_(std::move(fn)) {}
  Points evaluate(const Points& s) const override { return fn_(s); }

 private:
  std::function<Points(const Points&)> fn_;
};

}  // namespace atlas::registration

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

/// C scalar fields on S^2 read together at unit points: what the registration's feature term
/// (registration/register_surfaces.h) compares. Implementations: FunctionFieldSource (closed form)
/// and pipeline::feature_source (per-vertex values of a mesh through its spherical embedding, one
/// point location for all channels).
class FieldSource {
 public:
  virtual ~FieldSource() = default;
  /// #P x channels() values at unit points s (#P x 3). Must be thread-safe.
  virtual Eigen::MatrixXd evaluate(const Points& s) const = 0;
  virtual int channels() const = 0;
};

/// Fields in closed form (tests, synthetic features).
class FunctionFieldSource final : public FieldSource {
 public:
  FunctionFieldSource(int channels, std::function<Eigen::MatrixXd(const Points&)> fn) : channels_(channels), fn_(std::move(fn)) {}
  Eigen::MatrixXd evaluate(const Points& s) const override { return fn_(s); }
  int channels() const override { return channels_; }

 private:
  int channels_;
  std::function<Eigen::MatrixXd(const Points&)> fn_;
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

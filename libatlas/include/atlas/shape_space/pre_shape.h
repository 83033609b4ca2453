#pragma once
/// A point of the pre-shape space: a surface f: S^2 -> R^3 on a sphere::Grid, centred at its
/// area-weighted centroid and scaled to unit area (qmap/surface.h), with its landmarks at the
/// collection's standard positions (grid nodes). Every shape-space operation (log and exp maps,
/// the tangent metric, distances) takes pre-shapes, so these preconditions are checked once, here.
///
/// A PreShape is an immutable value; copies share their data (grid, surface, q-map and the
/// tangent-space data computed on first use), so it is cheap to copy and safe to read from
/// several threads. The grid may be shared by many pre-shapes (the constructor taking a
/// shared_ptr), which matters for collections: a default grid is 0.75 MB, a surface 0.25 MB.
#include <memory>
#include <mutex>
#include <vector>

#include "atlas/qmap/surface.h"
#include "atlas/sphere/grid.h"
#include "atlas/sphere/landmark_warp.h"
#include "atlas/sphere/surface_source.h"

namespace atlas::shape_space {

class PreShape {
 public:
  /// Tolerance of the pre-shape checks: |centroid| and |area - 1| (the surface is unit-area, so
  /// both are relative). normalise() reaches 1e-15; 1e-8 leaves room for surfaces that went
  /// through a file with 17 digits or a different summation order.
  static constexpr double kTolerance = 1e-8;

  /// @param f          #N x 3 surface on `grid`, centroid 0 and area 1 (to kTolerance)
  /// @param landmarks  n x 3 standard landmark positions, unit vectors at grid nodes (may be empty)
  /// @param source     where registration evaluates f between nodes (default: bilinear
  ///                   interpolation of f, sphere::GridSurfaceSource); e.g. the normalised mesh
  ///                   through its embedding (param::SphericalMesh). Must describe the same surface.
  /// @throws InvalidArgument (sizes, landmarks not unit vectors at nodes), NumericalError
  ///         (non-finite values, not centred or not unit area: use normalised()).
  PreShape(std::shared_ptr<const sphere::Grid> grid, Points f, Points landmarks = Points(),
           std::shared_ptr<const sphere::SurfaceSource> source = nullptr);
  PreShape(const sphere::Grid& grid, Points f, Points landmarks = Points(),
           std::shared_ptr<const sphere::SurfaceSource> source = nullptr);

  /// Normalise f first (qmap::normalise; `info` receives the centroid and scale removed).
  static PreShape normalised(std::shared_ptr<const sphere::Grid> grid, const Points& f, Points landmarks = Points(),
                             qmap::Normalisation* info = nullptr);
  static PreShape normalised(const sphere::Grid& grid, const Points& f, Points landmarks = Points(),
                             qmap::Normalisation* info = nullptr);

  const sphere::Grid& grid() const { return *s_->grid; }
  const std::shared_ptr<const sphere::Grid>& shared_grid() const { return s_->grid; }
  /// The surface, #N x 3.
  const Points& surface() const { return s_->f; }
  /// Its q-map Q(f) = sqrt(|a|) f, #N x 3.
  const Points& q() const { return s_->q; }
  /// n x 3 standard landmark positions and their grid node indices.
  const Points& landmarks() const { return s_->landmarks; }
  const std::vector<int>& landmark_nodes() const { return s_->nodes; }
  /// Where registration evaluates this surface.
  const sphere::SurfaceSource& source() const { return *s_->source; }

  /// The same shape on another surface source (e.g. its mesh); the grid samples are unchanged.
  PreShape with_source(std::shared_ptr<const sphere::SurfaceSource> source) const;

  struct TangentData;  ///< tangent-space data computed on first use (shape_space/tangent_space.cpp)
  const TangentData& tangent_data() const;

 private:
  struct State {
    std::shared_ptr<const sphere::Grid> grid;
    Points f, q, landmarks;
    std::vector<int> nodes;
    std::shared_ptr<const sphere::SurfaceSource> source;
    mutable std::shared_ptr<const TangentData> tangent;
    mutable std::once_flag tangent_once;
  };
  explicit PreShape(std::shared_ptr<State> s) : s_(std::move(s)) {}
  std::shared_ptr<State> s_;
};

/// The one way a grid surface whose landmarks sit at arbitrary directions joins a standard layout:
/// resample it through the landmark warp W with W(standard_k) = landmark_dirs_k (so f o W has its
/// landmarks at the standard positions), then normalise. Used for grid-surface files; meshes get
/// their landmarks placed by the parameterisation instead (param/parameterise_shape.h).
/// @param landmark_dirs, standard  n x 3 unit vectors; standard at grid nodes
/// @param warp  if non-null, the warp used (its steps and smallest cell ratio)
/// @throws NumericalError when the warp folds even with 8x the steps (the landmark configuration
///         cannot be reached without tearing), and as PreShape.
PreShape warp_to_layout(std::shared_ptr<const sphere::Grid> grid, const Points& f, const Points& landmark_dirs,
                        const Points& standard, sphere::WarpResult* warp = nullptr);

}  // namespace atlas::shape_space

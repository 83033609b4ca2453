#pragma once
// Renders for the benchmarks: the library's software renderer (atlas/report/render.h).
#include <vector>

#include "atlas/report/render.h"
#include "png_plot.h"

namespace bench {

/// Meshes side by side, one per frame of `frame` x `frame` pixels, all at one scale; `view` maps
/// world coordinates to camera coordinates (x right, y up, looking along -z).
inline Plot render_strip(const std::vector<atlas::mesh::TriMesh>& meshes, const Eigen::Matrix3d& view, int frame) {
  atlas::report::Camera c;
  c.view = view;
  c.frame = frame;
  return Plot(atlas::report::render_strip(meshes, c));
}

}  // namespace bench

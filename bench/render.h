#pragma once
// A small software renderer for the benchmarks: orthographic view, z-buffer, Lambert shading,
// drawn into a bench::Plot (png_plot.h). Enough to look at shapes and geodesic paths.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "atlas/mesh/tri_mesh.h"
#include "png_plot.h"

namespace bench {

/// Renders meshes side by side, one per frame of size `frame` x `frame` pixels, all at one scale.
/// `view` maps world coordinates to camera coordinates (x right, y up, looking along -z).
inline Plot render_strip(const std::vector<atlas::mesh::TriMesh>& meshes, const Eigen::Matrix3d& view, int frame) {
  Plot plot(frame * static_cast<int>(meshes.size()), frame);
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  std::vector<atlas::Points> cam;
  for (const auto& m : meshes) {
    atlas::Points c = m.V * view.transpose();
    for (Eigen::Index v = 0; v < c.rows(); ++v)
      for (int d = 0; d < 2; ++d) {
        lo[d] = std::min(lo[d], c(v, d));
        hi[d] = std::max(hi[d], c(v, d));
      }
    cam.push_back(std::move(c));
  }
  // one scale for every frame; each frame centred on its own mesh's box
  const double scale = 0.9 * frame / std::max(hi[0] - lo[0], hi[1] - lo[1]);
  std::vector<double> depth(static_cast<size_t>(frame) * frame);
  for (size_t i = 0; i < meshes.size(); ++i) {
    std::fill(depth.begin(), depth.end(), -std::numeric_limits<double>::infinity());
    const atlas::Points& c = cam[i];
    const Eigen::Vector3d mid = 0.5 * (c.colwise().minCoeff() + c.colwise().maxCoeff()).transpose();
    auto sx = [&](double x) { return (x - mid.x()) * scale + 0.5 * frame; };
    auto sy = [&](double y) { return 0.5 * frame - (y - mid.y()) * scale; };
    const auto& F = meshes[i].F;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d a = c.row(F(f, 0)), b = c.row(F(f, 1)), d = c.row(F(f, 2));
      const Eigen::Vector3d n = (b - a).cross(d - a);
      if (!(n.norm() > 0)) continue;
      const double shade = 0.25 + 0.7 * std::abs(n.normalized().z());
      const std::uint8_t g = static_cast<std::uint8_t>(255 * shade);
      const double x0 = sx(a.x()), y0 = sy(a.y()), x1 = sx(b.x()), y1 = sy(b.y()), x2 = sx(d.x()), y2 = sy(d.y());
      const int xmin = std::max(0, static_cast<int>(std::floor(std::min({x0, x1, x2}))));
      const int xmax = std::min(frame - 1, static_cast<int>(std::ceil(std::max({x0, x1, x2}))));
      const int ymin = std::max(0, static_cast<int>(std::floor(std::min({y0, y1, y2}))));
      const int ymax = std::min(frame - 1, static_cast<int>(std::ceil(std::max({y0, y1, y2}))));
      const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
      if (std::abs(area) < 1e-12) continue;
      for (int y = ymin; y <= ymax; ++y)
        for (int x = xmin; x <= xmax; ++x) {
          const double px = x + 0.5, py = y + 0.5;
          const double w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / area;
          const double w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / area;
          const double w2 = 1 - w0 - w1;
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          const double z = w0 * a.z() + w1 * b.z() + w2 * d.z();
          double& zb = depth[static_cast<size_t>(y) * frame + x];
          if (z <= zb) continue;
          zb = z;
          plot.pixel(static_cast<int>(i) * frame + x, y, {g, g, static_cast<std::uint8_t>(std::min(255, g + 20))});
        }
    }
  }
  return plot;
}

}  // namespace bench

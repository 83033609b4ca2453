// Headless software rendering of meshes (see render.h).
#include "atlas/report/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "atlas/core/error.h"

namespace atlas::report {

Camera camera_from(double azimuth, double elevation, int frame) {
  // camera looks along -z_cam; its z axis points from the origin to the eye
  const Eigen::Vector3d eye(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  const Eigen::Vector3d up0(0, 0, 1);
  Eigen::Vector3d right = up0.cross(eye);
  if (right.norm() < 1e-9) right = Eigen::Vector3d(0, 1, 0).cross(eye);
  right.normalize();
  const Eigen::Vector3d up = eye.cross(right);
  Camera c;
  c.view.row(0) = right.transpose();
  c.view.row(1) = up.transpose();
  c.view.row(2) = eye.transpose();
  c.frame = frame;
  return c;
}

Image render_strip(const std::vector<mesh::TriMesh>& meshes, const Camera& camera, const std::vector<std::vector<Rgb>>& colours) {
  ATLAS_REQUIRE(!meshes.empty() && camera.frame >= 8, "render_strip: no meshes, or a frame under 8 pixels");
  ATLAS_REQUIRE(colours.empty() || colours.size() == meshes.size(), "render_strip: one colour list per mesh");
  const int frame = camera.frame;
  Image img(frame * static_cast<int>(meshes.size()), frame);
  std::vector<Points> cam;
  for (size_t i = 0; i < meshes.size(); ++i) {
    ATLAS_REQUIRE(colours.empty() || colours[i].empty() || colours[i].size() == static_cast<size_t>(meshes[i].V.rows()),
                  "render_strip: a colour list does not match its mesh");
    cam.push_back(meshes[i].V * camera.view.transpose());
  }
  // one scale for every frame (sizes compare); each frame centred on its own mesh's box
  double extent = 0;
  for (const auto& c : cam)
    if (c.rows()) extent = std::max(extent, (c.colwise().maxCoeff() - c.colwise().minCoeff()).head<2>().maxCoeff());
  const double scale = extent > 0 ? 0.9 * frame / extent : 1.0;
  std::vector<double> depth(static_cast<size_t>(frame) * frame);
  for (size_t i = 0; i < meshes.size(); ++i) {
    std::fill(depth.begin(), depth.end(), -std::numeric_limits<double>::infinity());
    const Points& c = cam[i];
    if (!c.rows()) continue;
    const Eigen::Vector3d mid = 0.5 * (c.colwise().minCoeff() + c.colwise().maxCoeff()).transpose();
    auto sx = [&](double x) { return (x - mid.x()) * scale + 0.5 * frame; };
    auto sy = [&](double y) { return 0.5 * frame - (y - mid.y()) * scale; };
    const auto& F = meshes[i].F;
    const bool coloured = !colours.empty() && !colours[i].empty();
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d a = c.row(F(f, 0)), b = c.row(F(f, 1)), d = c.row(F(f, 2));
      const Eigen::Vector3d n = (b - a).cross(d - a);
      if (!(n.norm() > 0)) continue;
      const double shade = 0.3 + 0.7 * std::abs(n.normalized().z());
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
          Rgb base = {200, 200, 215};
          if (coloured) {
            const auto& col = colours[i];
            for (int k = 0; k < 3; ++k)
              base[k] = static_cast<std::uint8_t>(std::clamp(w0 * col[F(f, 0)][k] + w1 * col[F(f, 1)][k] + w2 * col[F(f, 2)][k], 0.0, 255.0));
          }
          Rgb out;
          for (int k = 0; k < 3; ++k) out[k] = static_cast<std::uint8_t>(std::lround(base[k] * shade));
          img.pixel(static_cast<int>(i) * frame + x, y, out);
        }
    }
  }
  return img;
}

}  // namespace atlas::report

#pragma once
/// A small software renderer for figures: orthographic view, z-buffer, Lambert shading (headless;
/// no GPU). Meshes are drawn side by side in square frames, all at one scale, so that sizes
/// compare. Cost: linear in the faces and the covered pixels.
#include <vector>

#include "atlas/core/types.h"
#include "atlas/mesh/tri_mesh.h"
#include "atlas/report/image.h"

namespace atlas::report {

/// The camera: view rotates world coordinates to camera coordinates (x right, y up, looking
/// along -z); frame is the side of each square frame in pixels.
struct Camera {
  Eigen::Matrix3d view = Eigen::Matrix3d::Identity();
  int frame = 200;
};

/// A camera looking from azimuth `azimuth` and elevation `elevation` (radians) at the origin,
/// with world +z up.
Camera camera_from(double azimuth, double elevation, int frame = 200);

/// Renders the meshes in a row of frames. @param colours  per mesh, one colour per vertex that
/// shading modulates (empty: grey). @throws InvalidArgument when a colour list has the wrong size.
Image render_strip(const std::vector<mesh::TriMesh>& meshes, const Camera& camera,
                   const std::vector<std::vector<Rgb>>& colours = {});

}  // namespace atlas::report

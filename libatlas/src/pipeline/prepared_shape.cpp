#include "atlas/pipeline/prepared_shape.h"

#include <cmath>

#include <string>

#include "atlas/core/error.h"
#include "atlas/pipeline/mesh_input.h"

namespace atlas::pipeline {

PreparedShape prepare_shape(const mesh::TriMesh& mesh, const std::vector<int>& landmarks,
                            const std::optional<Points>& targets, const sphere::Grid& grid, const param::ParamOptions& opts) {
  PreparedShape s;
  s.param = param::parameterise_shape(mesh, landmarks, targets, grid, opts);
  if (s.param.distortion.flipped > 0)
    throw NumericalError(std::to_string(s.param.distortion.flipped) + " flipped faces in the spherical embedding");
  s.f = qmap::normalise(grid, s.param.samples, &s.normalisation);
  return s;
}

std::shared_ptr<const param::SphericalMesh> normalised_mesh_source(const mesh::TriMesh& mesh, const Points& embedding,
                                                                   const qmap::Normalisation& normalisation) {
  mesh::TriMesh m = mesh;
  m.V = normalisation.apply(m.V);
  return std::make_shared<const param::SphericalMesh>(std::move(m), embedding);
}

shape_space::PreShape to_pre_shape(const PreparedShape& s, std::shared_ptr<const sphere::Grid> grid,
                                   const Points& standard, const mesh::TriMesh* mesh) {
  std::shared_ptr<const sphere::SurfaceSource> source;
  if (mesh) source = normalised_mesh_source(*mesh, s.param.embedding, s.normalisation);
  return shape_space::PreShape(std::move(grid), s.f, standard, std::move(source));
}

shape_space::PreShape mesh_pre_shape(const std::string& mesh_path, const std::string& landmark_path,
                                     std::shared_ptr<const sphere::Grid> grid, const io::StandardLandmarks& layout,
                                     const param::ParamOptions& opts) {
  const Points& standard = layout.positions;
  if (landmark_path.empty() && standard.rows() > 0)
    throw IoError(mesh_path, "no landmark file given, and the atlas's shapes have " + std::to_string(standard.rows()) +
                                 " landmarks: give the mesh's landmark file (the same landmarks, names and order)");
  const MeshInput in = read_mesh_input(mesh_path, landmark_path);
  if (in.landmarks.size() != standard.rows())
    throw IoError(landmark_path, std::to_string(in.landmarks.size()) + " landmarks, the atlas's shapes have " +
                                     std::to_string(standard.rows()));
  // the same landmarks in the same order: a registration holds landmark k onto the layout's k
  if (!layout.names.empty() && in.landmarks.names() != layout.names) {
    std::string want;
    for (const auto& n : layout.names) want += (want.empty() ? "" : ", ") + n;
    throw IoError(landmark_path, "landmarks named differently from the atlas's (" + want +
                                     "; every shape needs the same landmarks, same names, same order)");
  }
  if (in.landmarks.mirror_pairs != layout.mirror_pairs)
    throw IoError(landmark_path, "its left/right pairs differ from the atlas's (every shape needs the same pairs)");
  const PreparedShape ps = prepare_shape(in.mesh, in.landmarks.vertices(), standard, *grid, opts);
  return to_pre_shape(ps, std::move(grid), standard);
}

param::ParamOptions atlas_param_options(const io::AtlasReader& r) {
  return recorded_param_options(r).value_or(param::ParamOptions{});
}

std::optional<param::ParamOptions> recorded_param_options(const io::AtlasReader& r) {
  param::ParamOptions o;
  for (const auto& id : r.shape_ids()) {
    const io::ShapeRecord s = r.shape(id);
    if (!s.grid_surface) continue;
    auto figure = [&](const char* key, double absent) {
      const auto it = s.quality.find(key);
      return it == s.quality.end() ? absent : it->second;
    };
    // a figure outside the range the commands take (a file edited by hand) leaves the default
    const double weight = figure("param_area_weight", 2.0);
    if (std::isfinite(weight) && weight >= 0 && weight <= 10) o.embed.area_weight = weight;
    const double starts = figure("param_embedding_starts", 1.0);
    if (starts >= 1 && starts <= param::EmbedOptions::kMaxStart + 1) o.embedding_starts = static_cast<int>(starts);
    return o;
  }
  return std::nullopt;
}

}  // namespace atlas::pipeline

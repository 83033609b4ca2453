#include "atlas/pipeline/prepared_shape.h"

#include <string>

#include "atlas/core/error.h"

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

}  // namespace atlas::pipeline

#pragma once
/// A mesh turned into a shape: parameterised onto the sphere with its landmarks on their standard
/// positions and resampled on the grid (param/parameterise_shape.h), then normalised (centroid 0,
/// unit area). The step every collection member goes through before registration.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/qmap/surface.h"
#include "atlas/shape_space/pre_shape.h"

namespace atlas::pipeline {

struct PreparedShape {
  param::ParamResult param;          ///< embedding, landmark targets, samples (mesh units), report
  Points f;                          ///< #N x 3 normalised grid surface
  qmap::Normalisation normalisation; ///< what was removed from param.samples to give f
};

/// Parameterise and normalise. @param targets  the collection's standard landmark positions
/// (n x 3 unit vectors), or none for the first shape (its own layout, returned in param.targets).
/// @throws as param::parameterise_shape, and NumericalError when the embedding has flipped faces.
PreparedShape prepare_shape(const mesh::TriMesh& mesh, const std::vector<int>& landmarks,
                            const std::optional<Points>& targets, const sphere::Grid& grid,
                            const param::ParamOptions& opts = {});

/// The mesh, normalised like the grid surface, through its spherical embedding: a surface source
/// that registration evaluates exactly (barycentric interpolation of the original vertices).
std::shared_ptr<const param::SphericalMesh> normalised_mesh_source(const mesh::TriMesh& mesh, const Points& embedding,
                                                                   const qmap::Normalisation& normalisation);

/// The prepared shape as a pre-shape on `grid` (shared), with `standard` landmark positions and,
/// when `mesh` is given, the normalised mesh as its registration source.
shape_space::PreShape to_pre_shape(const PreparedShape& s, std::shared_ptr<const sphere::Grid> grid,
                                   const Points& standard, const mesh::TriMesh* mesh = nullptr);

/// A mesh file with its landmark file as a pre-shape of a collection, without storing it: read and
/// checked (pipeline/mesh_input.h, safe repair), its landmarks checked against the collection's
/// layout (the same count, names in the same order, the same left/right pairs, as `atlas add`
/// requires), parameterised onto `grid` with its landmarks sent to layout.positions (with `opts`:
/// atlas_param_options for an atlas's query), normalised; registration then evaluates its grid
/// surface. What `atlas classify MESH` and `atlas query MESH` do with a new mesh.
/// @throws IoError (mesh, landmarks, landmarks that differ from the layout's), NumericalError
///         (parameterisation).
shape_space::PreShape mesh_pre_shape(const std::string& mesh, const std::string& landmarks,
                                     std::shared_ptr<const sphere::Grid> grid, const io::StandardLandmarks& layout,
                                     const param::ParamOptions& opts = {});

/// The parameterisation options an atlas's shapes were made with, as far as it records them, so
/// that a new mesh compared with them (a query) is parameterised the same way: the embedding's area
/// weight and its number of starts from the quality figures of the first parameterised shape
/// (quality/param_area_weight, param_embedding_starts; a figure that is absent means what was done
/// before it was recorded: area weight 2, one start). The defaults when no shape is parameterised.
/// Cost: reading one shape record.
param::ParamOptions atlas_param_options(const io::AtlasReader& r);
/// The same, or nothing when no shape of the atlas is parameterised.
std::optional<param::ParamOptions> recorded_param_options(const io::AtlasReader& r);

}  // namespace atlas::pipeline

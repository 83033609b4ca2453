#pragma once
/// Statistics of the shapes of an atlas (the layer over stats/, docs/statistics.md): read the
/// pre-shapes, compute, store the result in one commit, so that an interrupted run leaves the
/// atlas as it was (a rerun starts again from the beginning) and never a half-written mean.
///  - mean_in_atlas: the Karcher mean of some shapes, stored as /means/NAME with the shapes'
///    distances, shooting vectors and the descent's trace, and each shape's registration onto
///    it (/registrations/mean:NAME__ID). `atlas export ATLAS mean:NAME` writes it as a mesh.
///  - pca_in_atlas: tangent PCA at a stored mean (its shooting vectors), stored as /stats/pca
///    (and the statismo-style copy, docs/atlas-format.md).
///  - mode_shapes, sample_shapes: shapes along a mode, or drawn from the model, by the exp map.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/stats/karcher_mean.h"
#include "atlas/stats/tangent_pca.h"

namespace atlas::pipeline {

/// The ids of the shapes with this class label (in the order they were added); all parameterised
/// shapes when `label` is empty. @throws IoError when there are none.
std::vector<std::string> shapes_of_class(const io::AtlasReader& atlas, const std::string& label);

struct StoredMean {
  std::string name;
  std::vector<std::string> ids;
  stats::KarcherResult result;
};
/// The Karcher mean of the shapes `ids` (ids or names), stored under `name` (replacing a mean of
/// that name). @throws IoError (no such shape, not parameterised), AtlasBusy, InvalidArgument.
StoredMean mean_in_atlas(const std::string& atlas, const std::vector<std::string>& ids, const std::string& name,
                         const stats::KarcherOptions& opts = {},
                         const std::function<void(const stats::KarcherProgress&)>& progress = {});

/// A stored mean as a pre-shape (with the atlas's standard landmarks). @throws IoError.
shape_space::PreShape load_mean(const io::AtlasReader& atlas, const std::string& name);

struct StoredPca {
  std::string mean;
  std::vector<std::string> ids;
  stats::TangentPca pca;
};
/// Tangent PCA at the stored mean `mean` of its shapes' shooting vectors, `modes` kept (<= 0:
/// all), stored as the atlas's PCA model. @throws IoError (no such mean), AtlasBusy.
StoredPca pca_in_atlas(const std::string& atlas, const std::string& mean, int modes = 0);

/// exp_mu(t sqrt(lambda_k) e_k) for each t, normalised: shapes along mode k (0-based) of the
/// stored PCA model at its mean. @throws IoError (no model, k out of range).
std::vector<Points> mode_shapes(const std::string& atlas, int k, const std::vector<double>& t,
                                const shape_space::ExpOptions& opts = {});

/// n shapes drawn from the stored PCA model's Gaussian (stats::sample_tangent with `seed`),
/// mapped by the exp map at its mean and normalised; a sample whose shooting does not converge
/// takes the linear step mu + v. @throws IoError (no model).
std::vector<Points> sample_shapes(const std::string& atlas, int n, std::uint64_t seed,
                                  const shape_space::ExpOptions& opts = {});

}  // namespace atlas::pipeline

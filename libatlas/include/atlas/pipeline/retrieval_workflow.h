#pragma once
/// Retrieval in an atlas (`atlas query`, docs/statistics.md "Retrieval"): the K parameterised
/// shapes nearest to a query by the elastic distance, with the pruning of stats/retrieval.h
/// (geodesics that cannot enter the top K are skipped; the ranking equals the brute-force one).
/// The query is a new mesh (prepared like `atlas classify MESH`, not stored) or a stored shape,
/// which is then left out of the candidates (leave-one-out). The atlas is only read, except by
/// query_in_atlas, which stores what it found as a query record (/queries/NAME).
#include <functional>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/stats/retrieval.h"

namespace atlas::pipeline {

struct AtlasQuery {
  std::string query;                ///< the mesh's path, or the stored shape's id
  std::vector<std::string> ids;     ///< the candidates: the atlas's parameterised shapes in atlas order (less the query)
  std::vector<std::string> labels;  ///< their class labels ("" when none)
  stats::RetrievalResult result;    ///< indices into ids
};

/// A new mesh (with its landmark file) against every parameterised shape: d(shape, mesh), the
/// argument order of classify_mesh. @throws IoError (mesh, landmarks, atlas without parameterised
/// shapes or standard landmarks), NumericalError (parameterisation), InvalidArgument (options).
AtlasQuery query_mesh(const std::string& atlas, const std::string& mesh, const std::string& landmarks,
                      const stats::RetrievalOptions& opts = {},
                      const std::function<void(const stats::RetrievalProgress&)>& progress = {});

/// A stored shape (id or name) against the other parameterised shapes. Each pair is computed with
/// the earlier shape (in atlas order) as f1, as distances_in_atlas computes it, so the distances
/// equal the stored matrix's under the same options. @throws IoError (no such shape, not
/// parameterised, no other shape), InvalidArgument (options).
AtlasQuery query_shape(const std::string& atlas, const std::string& id, const stats::RetrievalOptions& opts = {},
                       const std::function<void(const stats::RetrievalProgress&)>& progress = {});

/// A query of a study (the query stage of `atlas run`, docs/config.md): a new mesh with its
/// landmark file, a name (its key in the atlas) and optionally its known class.
struct QueryItem {
  std::string name, mesh, landmarks, label;
};

struct QueryOptions {
  int k = 3;                 ///< nearest shapes retrieved, and the k of the k-NN vote
  bool class_means = true;   ///< also the distance to every class mean (pipeline/class_means.h), when the atlas has them
};

struct StoredQuery {
  io::QueryRecord record;
  bool computed = false;  ///< false: the stored record was up to date and nothing was computed
  double seconds = 0;
};

/// What a query's result depends on, as stored in its record's options (JSON): the SHA-256 of
/// the mesh and landmark files, k, class_means, the distance options, the candidates (their
/// number and the SHA-256 of their ids in atlas order) and, with class_means, each class mean's
/// class, name and creation time. @throws IoError (a file that cannot be read).
std::string query_inputs(const io::AtlasReader& atlas, const QueryItem& item, const QueryOptions& opts);

/// The query, resumable: when the atlas holds a record of that name with equal query_inputs, it
/// is returned (computed = false; a changed label or file path is rewritten, nothing else).
/// Otherwise the mesh is prepared as query_mesh prepares it (not stored as a shape), the k
/// nearest parameterised shapes are found by query_mesh's retrieval (stats::nearest_shapes,
/// exact with pruning), the predicted class is the k-NN vote (stats::knn_predict) of the
/// labelled ones among them ("" when none is labelled), and with class_means the distances to
/// the class means (class_mean_distances) give the nearest class mean; the record (with the
/// query's grid surface) is stored in one commit. `progress` gets (done, total) in distance
/// units: registrations, geodesics, class-mean distances (the total counts k geodesics until
/// more are computed). @throws IoError (mesh, landmarks, atlas without parameterised shapes or
/// standard landmarks), NumericalError (parameterisation), InvalidArgument (name, k < 1),
/// AtlasBusy.
StoredQuery query_in_atlas(const std::string& atlas, const QueryItem& item, const QueryOptions& opts = {},
                           const std::function<void(int, int)>& progress = {});

}  // namespace atlas::pipeline

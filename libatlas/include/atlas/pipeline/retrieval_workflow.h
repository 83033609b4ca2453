#pragma once
/// Retrieval in an atlas (`atlas query`, docs/statistics.md "Retrieval"): the K parameterised
/// shapes nearest to a query by the elastic distance, with the pruning of stats/retrieval.h
/// (geodesics that cannot enter the top K are skipped; the ranking equals the brute-force one).
/// The query is a new mesh (prepared like `atlas classify MESH`, not stored) or a stored shape,
/// which is then left out of the candidates (leave-one-out). The atlas is only read.
#include <functional>
#include <string>
#include <vector>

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

}  // namespace atlas::pipeline

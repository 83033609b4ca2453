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
#include <map>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/shape_distance.h"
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

/// What distances_in_atlas reports as pairs finish (from the calling thread).
struct DistancesProgress {
  int done = 0, total = 0;  ///< pairs computed in this run, of those to compute
};

struct StoredDistances {
  io::DistanceMatrix matrix;  ///< over `ids` (the requested shapes, in that order), every pair computed
  int computed = 0;           ///< pairs computed by this run
  int reused = 0;             ///< pairs already in the atlas (not recomputed)
  double seconds = 0;
};

/// The distance matrix of the shapes `ids` (ids or names; empty = every parameterised shape).
/// /distances holds every pair computed so far under one set of options (over the union of the
/// shapes ever asked for); pairs already there are reused; the missing ones
/// are computed in parallel (OpenMP over pairs, one shape_distance per thread; each is
/// deterministic, so the matrix does not depend on the thread count) and committed every `batch`
/// pairs, so an interrupted run loses at most the pairs in flight and a rerun computes only what is
/// missing. Stored options that differ from `opts` discard the old matrix. d(a, b) = d(b, a) with
/// the symmetric distance (`opts.symmetric`); with one-way distances both entries hold d(a onto b)
/// for a < b in the order of `ids`. @throws IoError (no such shape), AtlasBusy, InvalidArgument.
/// `parallel_pairs` (default): one pair per thread, each pair's loops then on one thread; false:
/// the pairs one after the other, each pair's loops on all threads. Measured (bench/distance_bench,
/// 20 TOSCA shapes, 190 pairs, 2 cores): 0.81 s per pair against 0.93 s, and 1.51 s on one thread
/// (docs/threads.md).
StoredDistances distances_in_atlas(const std::string& atlas, const std::vector<std::string>& ids,
                                   const shape_space::DistanceOptions& opts = {}, int batch = 8,
                                   const std::function<void(const DistancesProgress&)>& progress = {},
                                   bool parallel_pairs = true);

/// One distance-matrix run as every runner (the threads of distances_in_atlas, the MPI ranks of
/// cluster/mpi_distances.h) sees it: the requested shapes loaded, the stored matrix grown to hold
/// them (the union of the shapes ever asked for under these options), and the pairs still missing.
/// A runner computes shape_distance(grid, shapes[i], shapes[j], options) for each missing pair
/// (any order, anywhere: each is deterministic), records it, and commits with store_distance_job.
struct DistanceJob {
  std::vector<std::string> ids;                ///< the requested shapes (ids), in the order asked
  std::vector<shape_space::PreShape> shapes;   ///< their pre-shapes, same order, one shared grid
  shape_space::DistanceOptions options;        ///< with the atlas's standard landmarks
  std::string options_json;                    ///< as stored with /distances
  io::DistanceMatrix stored;                   ///< the grown matrix, with what is recorded so far
  std::vector<Eigen::Index> rows;              ///< ids[i] is row rows[i] of `stored`
  std::vector<std::pair<int, int>> missing;    ///< pairs (i < j, indices into ids) to compute
  int reused = 0;                              ///< requested pairs already stored
  bool layout_changed = false;                 ///< new shapes or options: store even with nothing to compute
  /// Record the distance of missing[task] (both entries of the symmetric matrix).
  void record(size_t task, double d);
  /// The requested block of `stored` (ids in the order asked).
  io::DistanceMatrix requested() const;
};
/// Load a job (the first half of distances_in_atlas). `load_shapes` false: `shapes` holds only
/// the first shape (for the landmark layout; what a plan needs). @throws as distances_in_atlas.
DistanceJob prepare_distance_job(const std::string& atlas, const std::vector<std::string>& ids,
                                 const shape_space::DistanceOptions& opts = {}, bool load_shapes = true);
/// Commit job.stored as /distances (one atomic commit). @throws AtlasBusy, AtlasWriteError.
void store_distance_job(const std::string& atlas, const DistanceJob& job);
/// The same through a writer the caller holds: a run that opens it before prepare_distance_job
/// and keeps it to the end holds the atlas's lock throughout, so no other writer can commit in
/// between (job.stored, the whole matrix, would otherwise overwrite the pairs it committed).
void store_distance_job(io::AtlasWriter& writer, const DistanceJob& job);

/// Distance tasks for any runner (threads here, a job array or MPI ranks elsewhere): a plan
/// splits the pairs that are missing from the atlas into `parts` independent tasks (round-robin,
/// so each has a similar share); run_distance_task computes one task without touching the atlas
/// (it only reads it); merge_distances stores the results of any number of tasks, checking that
/// they were computed with the atlas's options and shapes. Task and result files are JSON.
/// Shapes are named by id and carry a fingerprint (shape_fingerprint: the SHA-256 of the stored
/// grid surface), so that a task run against another atlas (ids are only sequence numbers), or a
/// result merged into one, is refused instead of storing another atlas's distances; task and
/// result files written before the fingerprints existed have none, and are taken by id alone.
struct DistanceTask {
  std::string atlas;                                   ///< the atlas it reads (the plan's absolute path)
  std::string options_json;                            ///< shape_space::DistanceOptions, as stored with /distances
  std::vector<std::pair<std::string, std::string>> pairs;  ///< shape ids
  std::map<std::string, std::string> fingerprints;     ///< id -> shape_fingerprint, for the ids of `pairs`
};
struct DistanceTaskResult {
  std::string options_json;
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<double> distances;
  std::map<std::string, std::string> fingerprints;     ///< the task's
  std::string source;  ///< the file it was read from ("" when made here): merge_distances names it in errors
};
/// SHA-256 (hex) of a shape's stored grid surface, the identity of the shape a distance is of.
/// @throws IoError (no such shape, not parameterised).
std::string shape_fingerprint(const io::AtlasReader& r, const std::string& id);
std::vector<DistanceTask> plan_distances(const std::string& atlas, const std::vector<std::string>& ids,
                                         const shape_space::DistanceOptions& opts, int parts);
/// @throws IoError naming the file (unreadable, not a task, bad options).
void write_distance_task(const std::string& path, const DistanceTask& task);
DistanceTask read_distance_task(const std::string& path);
DistanceTaskResult run_distance_task(const DistanceTask& task);
void write_distance_result(const std::string& path, const DistanceTaskResult& result);
DistanceTaskResult read_distance_result(const std::string& path);
/// Store the results' pairs in /distances (over the union of the shapes), one commit.
/// @throws IoError naming the result's file where it has one (options differ from each other or
///         from the stored matrix's, unknown shape, a fingerprint that is not the atlas's shape's:
///         the result is of another atlas, or the shape was replaced), AtlasBusy.
StoredDistances merge_distances(const std::string& atlas, const std::vector<DistanceTaskResult>& results);

/// A new mesh classified against the labelled shapes of an atlas without storing it: read and
/// checked (safe repair), parameterised onto the atlas grid with its landmarks sent to the
/// standard positions (default parameterisation options), its distance to every labelled shape
/// (in parallel), then the k-NN vote (stats::knn_predict). @throws IoError (mesh, landmarks,
/// atlas without labelled shapes or standard landmarks), NumericalError (parameterisation).
struct MeshClassification {
  std::string predicted;
  std::vector<std::pair<std::string, double>> neighbours;  ///< (id, distance), nearest first, all labelled shapes
  std::vector<std::string> labels;                         ///< the neighbours' labels, same order
};
MeshClassification classify_mesh(const std::string& atlas, const std::string& mesh, const std::string& landmarks, int k,
                                 const shape_space::DistanceOptions& opts = {});

/// The shapes' class labels (in the order of `ids`). @throws IoError (no such shape).
std::vector<std::string> labels_of(const io::AtlasReader& atlas, const std::vector<std::string>& ids);

/// The L2 distances of the shapes' q-maps on the grid, without any registration (n x n): the
/// baseline the elastic distance is compared with. Cost: O(n^2 N).
Eigen::MatrixXd q_distance_matrix(const io::AtlasReader& atlas, const std::vector<std::string>& ids);

}  // namespace atlas::pipeline

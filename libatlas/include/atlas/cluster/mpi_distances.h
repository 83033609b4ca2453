#pragma once
/// Distance matrices over MPI (`mpirun -n P atlas distances ATLAS --mpi`, docs/cluster.md).
///
/// Rank 0 reads the atlas (pipeline::prepare_distance_job: the requested shapes, the stored
/// matrix, the pairs still missing) and broadcasts the grid, the options and the shapes' grid
/// surfaces, so the other ranks need no access to the atlas file. The missing pairs then form one
/// queue on rank 0: every rank (rank 0 included) runs omp_get_max_threads() compute threads, and a
/// thread that is free takes the next pair (rank 0's threads from the queue directly, the other
/// ranks' through a request to rank 0 that also carries their finished distances), so a slow pair
/// holds up only the thread computing it. Rank 0 records every distance and commits /distances
/// every `batch` new pairs and at the end (one atomic commit each, io::AtlasWriter); a job that is
/// killed, or loses a rank, keeps every committed pair, and a rerun computes only the rest.
/// Each distance is pipeline's shape_distance on one thread, so the matrix is bitwise the one
/// distances_in_atlas computes, whatever the number of ranks and threads.
///
/// MPI is optional at build time (ATLAS_WITH_MPI): without it mpi_available() is false and
/// MpiSession throws. The header needs no MPI: the MPI calls stay in the .cpp file.
#include <functional>
#include <string>
#include <vector>

#include "atlas/pipeline/statistics_workflow.h"

namespace atlas::cluster {

/// Whether this build of the library has MPI.
bool mpi_available();

/// MPI for the lifetime of the object: MPI_Init_thread (MPI_THREAD_FUNNELED: only the thread
/// that made the session calls MPI) and MPI_Finalize. One per process. Started without mpirun it
/// is a job of one rank. @throws Error (built without MPI; MPI already initialised).
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

/// Raised on the ranks other than 0 when the job fails: rank 0 throws (and reports) the error
/// itself, the others throw this one, whose message says so.
class RemoteFailure : public Error {
 public:
  using Error::Error;
};

/// What a rank did (every rank returns one; rank 0's also holds the matrix).
struct MpiDistances {
  pipeline::StoredDistances result;  ///< rank 0: as distances_in_atlas; others: computed = pairs this rank computed
  int rank = 0, ranks = 1, threads = 1;
  std::vector<int> pairs_per_rank;   ///< rank 0: pairs computed by each rank
  int commits = 0;                   ///< rank 0: commits of /distances
};

/// The distance matrix of the shapes `ids` of `atlas` over the ranks of the session (called on
/// every rank with the same arguments; only rank 0 opens the atlas). `progress` is called on
/// rank 0, from the calling thread, as pairs come in. A pair that fails stops the job: rank 0
/// commits what is finished and throws a NumericalError with the pair's error (naming both
/// shapes and the rank), the other ranks throw RemoteFailure; an atlas that cannot be written
/// stops it the same way with the writer's error. The options are those that survive the JSON
/// stored with /distances (pipeline/options_json.h) on every rank, rank 0 included.
/// @throws as pipeline::distances_in_atlas on rank 0.
MpiDistances distances_over_mpi(const MpiSession& session, const std::string& atlas, const std::vector<std::string>& ids,
                                const shape_space::DistanceOptions& opts = {}, int batch = 8,
                                const std::function<void(const pipeline::DistancesProgress&)>& progress = {});

}  // namespace atlas::cluster

// The MPI runner of distance matrices (mpi_distances.h). Protocol, all on MPI_COMM_WORLD:
//  - set-up (collective): rank 0 broadcasts a status and, when the job could be prepared, the
//    options (JSON), the landmarks, the grid's size, the number of pairs and shapes, then each
//    shape's grid surface and the pairs;
//  - work: a rank other than 0 sends kRequest messages {want, final, k, (task, distance) x k} as
//    doubles (task indices and the counts are small integers, exact as doubles; the distances go
//    bit for bit); rank 0 answers each non-final request with kTasks {no_more, task...} (ints), at
//    most `want` tasks. A pair that throws is sent as kError (its message) before the next
//    request. A rank leaves when rank 0 said no_more and its own threads are idle, with a final
//    request (no answer). Rank 0 stops when the queue is empty, no pair is in flight and every
//    other rank has left;
//  - end (collective): rank 0 broadcasts whether the job failed, so every rank exits alike.
// Only each rank's master thread calls MPI (MPI_THREAD_FUNNELED); it polls with MPI_Iprobe and
// sleeps a millisecond when there is nothing to do, so it takes next to no time from the compute
// threads beside it (a blocking receive would spin on a core in most MPI libraries).
#include "atlas/cluster/mpi_distances.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "atlas/core/error.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/shape_space/shape_distance.h"

#if ATLAS_WITH_MPI
#include <mpi.h>
#endif
#if ATLAS_WITH_OPENMP
#include <omp.h>
#endif

namespace atlas::cluster {

#if !ATLAS_WITH_MPI

bool mpi_available() { return false; }
MpiSession::MpiSession() {
  throw Error("this build of ShapeAtlas has no MPI (install Debian's libopenmpi-dev and reconfigure; docs/cluster.md)");
}
MpiSession::~MpiSession() = default;
MpiDistances distances_over_mpi(const MpiSession&, const std::string&, const std::vector<std::string>&,
                                const shape_space::DistanceOptions&, int, const std::function<void(const pipeline::DistancesProgress&)>&) {
  throw Error("this build of ShapeAtlas has no MPI");
}

#else

bool mpi_available() { return true; }

MpiSession::MpiSession() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) throw Error("MPI is already initialised in this process (one MpiSession per process)");
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) throw Error("MPI_Init_thread failed");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw Error("the MPI library does not support threads (MPI_THREAD_FUNNELED is needed)");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

namespace {

enum Tag : int { kRequest = 11, kTasks = 12, kError = 13 };

void bcast_int(long long& v) { MPI_Bcast(&v, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD); }

void bcast_string(std::string& s) {
  long long n = static_cast<long long>(s.size());
  bcast_int(n);
  s.resize(static_cast<size_t>(n));
  if (n > 0) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
}

void bcast_doubles(double* p, long long n) {
  // in pieces below INT_MAX elements
  constexpr long long kPiece = 1LL << 28;
  for (long long at = 0; at < n; at += kPiece)
    MPI_Bcast(p + at, static_cast<int>(std::min(kPiece, n - at)), MPI_DOUBLE, 0, MPI_COMM_WORLD);
}

void bcast_points(Points& p) {
  long long rows = p.rows();
  bcast_int(rows);
  p.resize(static_cast<Eigen::Index>(rows), 3);
  bcast_doubles(p.data(), rows * 3);
}

void sleep_a_little() { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }

// The message of the exception being handled (call inside a catch block).
std::string current_error() {
  try {
    throw;
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown error";
  }
}

// What the compute threads of one rank share with its master thread.
struct Board {
  std::mutex mu;
  std::condition_variable wake;    // compute threads wait on it for work or the end
  std::deque<int> queue;           // tasks to compute (rank 0: the whole queue)
  bool closed = false;             // no more tasks will be queued: a thread with none leaves
  int busy = 0;                    // threads computing a pair
  std::vector<std::pair<int, double>> done;        // finished, not yet taken by the master
  struct Failure {
    int task;
    std::string what;  // the error, naming the pair
  };
  std::vector<Failure> failed;  // pairs that threw
};

// A compute thread: pairs from the board until it is closed and empty.
void compute_loop(Board& b, const std::vector<std::pair<int, int>>& pairs, const std::vector<Points>& surfaces,
                  const std::vector<std::string>& ids, const sphere::Grid& grid, const shape_space::DistanceOptions& o) {
  for (;;) {
    int t = -1;
    {
      std::unique_lock<std::mutex> lock(b.mu);
      b.wake.wait(lock, [&] { return !b.queue.empty() || b.closed; });
      if (b.queue.empty()) return;
      t = b.queue.front();
      b.queue.pop_front();
      ++b.busy;
    }
    const auto [i, j] = pairs[static_cast<size_t>(t)];
    try {
      const double d = shape_space::shape_distance(grid, surfaces[static_cast<size_t>(i)], surfaces[static_cast<size_t>(j)], o).distance;
      std::lock_guard<std::mutex> lock(b.mu);
      b.done.emplace_back(t, d);
      --b.busy;
    } catch (...) {
      const std::string what = current_error();
      std::lock_guard<std::mutex> lock(b.mu);
      b.failed.push_back({t, "the distance of " + ids[static_cast<size_t>(i)] + " and " + ids[static_cast<size_t>(j)] + ": " + what});
      --b.busy;
    }
  }
}

// The compute threads and the master (the calling thread, which runs `master`) of one rank. The
// compute threads are plain threads, each with OpenMP set to one thread, so a distance's own
// loops run on the thread computing it (as inside distances_in_atlas's parallel loop).
template <class Master>
void run_rank(Board& b, int threads, const std::vector<std::pair<int, int>>& pairs, const std::vector<Points>& surfaces,
              const std::vector<std::string>& ids, const sphere::Grid& grid, const shape_space::DistanceOptions& o, Master&& master) {
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k)
    pool.emplace_back([&] {
#if ATLAS_WITH_OPENMP
      omp_set_num_threads(1);
#endif
      compute_loop(b, pairs, surfaces, ids, grid, o);
    });
  std::exception_ptr error;
  try {
    master();
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(b.mu);  // let the compute threads go, whatever happened
    b.closed = true;
    b.queue.clear();
    b.wake.notify_all();
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

MpiDistances distances_over_mpi(const MpiSession& session, const std::string& atlas, const std::vector<std::string>& wanted,
                                const shape_space::DistanceOptions& opts, int batch,
                                const std::function<void(const pipeline::DistancesProgress&)>& progress) {
  ATLAS_REQUIRE(batch >= 1, "distances_over_mpi: batch must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  const int rank = session.rank(), ranks = session.size();
  MpiDistances out;
  out.rank = rank;
  out.ranks = ranks;
#if ATLAS_WITH_OPENMP
  out.threads = std::max(1, omp_get_max_threads());
#endif
  // set-up: rank 0 prepares, everybody receives
  std::optional<pipeline::DistanceJob> job;
  std::optional<io::AtlasWriter> writer;  // rank 0 holds the atlas's lock for the whole run (see distances_in_atlas)
  std::exception_ptr setup_error;
  long long status = 0;
  std::string message;
  if (rank == 0) {
    try {
      writer.emplace(atlas);
      job = pipeline::prepare_distance_job(atlas, wanted, opts);
    } catch (const std::exception& e) {
      setup_error = std::current_exception();
      status = 1;
      message = e.what();
    }
  }
  bcast_int(status);
  bcast_string(message);
  if (status != 0) {
    if (rank == 0) std::rethrow_exception(setup_error);
    throw RemoteFailure("rank 0 could not start the job: " + message);
  }
  std::string options_json = rank == 0 ? job->options_json : std::string();
  bcast_string(options_json);
  // every rank (rank 0 too) computes with the options as stored, so a pair's distance does not
  // depend on the rank that computed it (what JSON does not carry, e.g. callbacks, is left out)
  shape_space::DistanceOptions o = pipeline::distance_options_from_json(options_json);
  if (rank == 0) o.landmarks = job->options.landmarks;
  bcast_points(o.landmarks);
  long long n_theta = rank == 0 ? job->shapes.front().grid().n_theta() : 0;
  long long n_phi = rank == 0 ? job->shapes.front().grid().n_phi() : 0;
  long long n_shapes = rank == 0 ? static_cast<long long>(job->shapes.size()) : 0;
  long long n_pairs = rank == 0 ? static_cast<long long>(job->missing.size()) : 0;
  bcast_int(n_theta);
  bcast_int(n_phi);
  bcast_int(n_shapes);
  bcast_int(n_pairs);
  const sphere::Grid grid(static_cast<int>(n_theta), static_cast<int>(n_phi));
  std::vector<Points> surfaces(static_cast<size_t>(n_shapes));
  std::vector<std::string> ids(static_cast<size_t>(n_shapes));
  for (long long s = 0; s < n_shapes; ++s) {
    if (rank == 0) {
      surfaces[static_cast<size_t>(s)] = job->shapes[static_cast<size_t>(s)].surface();
      ids[static_cast<size_t>(s)] = job->ids[static_cast<size_t>(s)];
    }
    bcast_points(surfaces[static_cast<size_t>(s)]);
    bcast_string(ids[static_cast<size_t>(s)]);
  }
  std::vector<int> flat(static_cast<size_t>(2 * n_pairs));
  if (rank == 0)
    for (long long t = 0; t < n_pairs; ++t) {
      flat[static_cast<size_t>(2 * t)] = job->missing[static_cast<size_t>(t)].first;
      flat[static_cast<size_t>(2 * t + 1)] = job->missing[static_cast<size_t>(t)].second;
    }
  if (n_pairs > 0) MPI_Bcast(flat.data(), static_cast<int>(2 * n_pairs), MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<std::pair<int, int>> pairs(static_cast<size_t>(n_pairs));
  for (long long t = 0; t < n_pairs; ++t) pairs[static_cast<size_t>(t)] = {flat[static_cast<size_t>(2 * t)], flat[static_cast<size_t>(2 * t + 1)]};

  Board board;
  const int threads = out.threads;
  long long failed = 0;
  std::string failure;
  if (rank == 0) {
    out.result.reused = job->reused;
    out.pairs_per_rank.assign(static_cast<size_t>(ranks), 0);
    const int total = static_cast<int>(n_pairs);
    for (int t = 0; t < total; ++t) board.queue.push_back(t);
    int recorded = 0, since_commit = 0, in_flight_remote = 0, ranks_left = ranks - 1;
    std::string first_failure;
    std::exception_ptr local_failure;
    bool store_failed = false;
    auto commit = [&] {
      if (store_failed) return;
      try {
        pipeline::store_distance_job(*writer, *job);
        ++out.commits;
        since_commit = 0;
      } catch (const std::exception& e) {  // the atlas cannot be written: stop, tell the others, report this
        store_failed = true;
        if (first_failure.empty()) {
          first_failure = e.what();
          local_failure = std::current_exception();
        }
        std::lock_guard<std::mutex> lock(board.mu);
        board.queue.clear();
      }
    };
    auto take = [&](int want) {  // up to `want` tasks off the queue (rank 0's master)
      std::vector<int> got;
      std::lock_guard<std::mutex> lock(board.mu);
      while (static_cast<int>(got.size()) < want && !board.queue.empty()) {
        got.push_back(board.queue.front());
        board.queue.pop_front();
      }
      return got;
    };
    auto stop_queue = [&] {
      std::lock_guard<std::mutex> lock(board.mu);
      board.queue.clear();
    };
    auto master = [&] {
      std::vector<double> buf;
      for (;;) {
        bool did = false;
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (flag) {
          did = true;
          if (st.MPI_TAG == kError) {
            int len = 0;
            MPI_Get_count(&st, MPI_CHAR, &len);
            std::string what(static_cast<size_t>(len), '\0');
            MPI_Recv(what.data(), len, MPI_CHAR, st.MPI_SOURCE, kError, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            --in_flight_remote;
            if (first_failure.empty()) first_failure = what + " (rank " + std::to_string(st.MPI_SOURCE) + ")";
            stop_queue();
          } else if (st.MPI_TAG == kRequest) {
            int len = 0;
            MPI_Get_count(&st, MPI_DOUBLE, &len);
            buf.resize(static_cast<size_t>(len));
            MPI_Recv(buf.data(), len, MPI_DOUBLE, st.MPI_SOURCE, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            const int want = static_cast<int>(buf[0]), final = static_cast<int>(buf[1]), k = static_cast<int>(buf[2]);
            for (int r = 0; r < k; ++r) {
              job->record(static_cast<size_t>(buf[static_cast<size_t>(3 + 2 * r)]), buf[static_cast<size_t>(4 + 2 * r)]);
              ++out.pairs_per_rank[static_cast<size_t>(st.MPI_SOURCE)];
            }
            recorded += k;
            since_commit += k;
            in_flight_remote -= k;
            if (final) {
              --ranks_left;
            } else {
              std::vector<int> reply = take(want);
              in_flight_remote += static_cast<int>(reply.size());
              bool no_more;
              {
                std::lock_guard<std::mutex> lock(board.mu);
                no_more = board.queue.empty();
              }
              reply.insert(reply.begin(), no_more ? 1 : 0);
              MPI_Send(reply.data(), static_cast<int>(reply.size()), MPI_INT, st.MPI_SOURCE, kTasks, MPI_COMM_WORLD);
            }
          }
        }
        bool local_idle;
        {
          std::lock_guard<std::mutex> lock(board.mu);
          for (const auto& [t, d] : board.done) {
            job->record(static_cast<size_t>(t), d);
            ++out.pairs_per_rank[0];
          }
          if (!board.done.empty()) did = true;
          recorded += static_cast<int>(board.done.size());
          since_commit += static_cast<int>(board.done.size());
          board.done.clear();
          if (!board.failed.empty()) {
            if (first_failure.empty()) {  // the first failure is the one reported
              first_failure = board.failed.front().what + " (rank 0)";  // thrown as a NumericalError naming the pair
            }
            board.failed.clear();
            board.queue.clear();
          }
          local_idle = board.queue.empty() && board.busy == 0;
        }
        if (did && progress) progress({recorded, total});
        if (since_commit >= batch) commit();
        if (local_idle && in_flight_remote == 0 && ranks_left == 0) break;
        if (!did) sleep_a_little();
      }
      if (since_commit > 0 || (total == 0 && job->layout_changed)) commit();
    };
    try {
      run_rank(board, threads, pairs, surfaces, ids, grid, o, master);
    } catch (...) {
      // nothing expected is left to throw here (pairs and commits report through first_failure);
      // the other ranks may wait for an answer, so the job ends at once
      const std::string what = current_error();
      std::fprintf(stderr, "atlas: error: rank 0: %s\n", what.c_str());
      MPI_Abort(MPI_COMM_WORLD, 3);
    }
    failed = first_failure.empty() ? 0 : 1;
    failure = first_failure;
    bcast_int(failed);
    bcast_string(failure);
    if (failed) {
      if (local_failure) std::rethrow_exception(local_failure);
      throw NumericalError(failure);
    }
    out.result.computed = recorded;
    out.result.matrix = job->requested();
  } else {
    int computed = 0;
    auto master = [&] {
      bool pending = false, no_more = false;
      std::vector<double> msg;
      std::vector<int> reply;
      for (;;) {
        bool did = false;
        if (pending) {
          int flag = 0;
          MPI_Status st;
          MPI_Iprobe(0, kTasks, MPI_COMM_WORLD, &flag, &st);
          if (flag) {
            int len = 0;
            MPI_Get_count(&st, MPI_INT, &len);
            reply.resize(static_cast<size_t>(len));
            MPI_Recv(reply.data(), len, MPI_INT, 0, kTasks, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            pending = false;
            did = true;
            no_more = reply.at(0) != 0;
            std::lock_guard<std::mutex> lock(board.mu);
            for (size_t r = 1; r < reply.size(); ++r) board.queue.push_back(reply[r]);
            board.wake.notify_all();
          }
        }
        std::vector<std::pair<int, double>> done;
        std::vector<Board::Failure> bad;
        int idle;
        {
          std::lock_guard<std::mutex> lock(board.mu);
          done.swap(board.done);
          bad.swap(board.failed);
          idle = threads - board.busy - static_cast<int>(board.queue.size());
        }
        for (const auto& f : bad) {
          MPI_Send(f.what.data(), static_cast<int>(f.what.size()), MPI_CHAR, 0, kError, MPI_COMM_WORLD);
          did = true;
        }
        computed += static_cast<int>(done.size());
        if (!pending) {
          const bool finished = no_more && idle == threads;
          if (finished || !done.empty() || (!no_more && idle > 0)) {
            msg.assign({static_cast<double>(no_more ? 0 : std::max(idle, 0)), finished ? 1.0 : 0.0, static_cast<double>(done.size())});
            for (const auto& [t, d] : done) {
              msg.push_back(static_cast<double>(t));
              msg.push_back(d);
            }
            MPI_Send(msg.data(), static_cast<int>(msg.size()), MPI_DOUBLE, 0, kRequest, MPI_COMM_WORLD);
            did = true;
            if (finished) break;
            pending = true;
          }
        } else if (!done.empty()) {
          // an answer is on its way: keep these for the next request
          std::lock_guard<std::mutex> lock(board.mu);
          board.done.insert(board.done.begin(), done.begin(), done.end());
          computed -= static_cast<int>(done.size());
        }
        if (!did) sleep_a_little();
      }
    };
    run_rank(board, threads, pairs, surfaces, ids, grid, o, master);
    bcast_int(failed);
    bcast_string(failure);
    if (failed) throw RemoteFailure("the job failed on rank 0's report: " + failure);
    out.result.computed = computed;
  }
  out.result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

#endif

}  // namespace atlas::cluster

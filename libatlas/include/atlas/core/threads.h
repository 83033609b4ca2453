#pragma once
/// How many OpenMP threads a computation uses. Every top-level computation of libatlas
/// (register_surfaces, straighten, exp_map, the tangent data of a pre-shape, parameterise_shape)
/// opens a ThreadBudget: for its duration OpenMP uses as many threads as there are idle cores,
/// at least one and at most what the caller allows (omp_get_max_threads()), read from the
/// kernel's count of runnable tasks (/proc/loadavg) when it starts; the caller's setting comes
/// back at the end. On a machine whose cores are busy with other processes a second thread only
/// waits for a core, so the budget gives it none (docs/threads.md). Results do not depend on the
/// thread count (every parallel loop is bitwise deterministic), so neither do they on the budget.
/// set_adaptive_threads(false), or ATLAS_FIXED_THREADS=1 in the environment, turns it off (the
/// caller's thread count is used as it is: benchmarks and the determinism tests do that).
namespace atlas {

class ThreadBudget {
 public:
  ThreadBudget();
  ~ThreadBudget();
  ThreadBudget(const ThreadBudget&) = delete;
  ThreadBudget& operator=(const ThreadBudget&) = delete;
  /// The threads granted (1 without OpenMP).
  int threads() const { return granted_; }

 private:
  int previous_ = 1, granted_ = 1;
  bool changed_ = false;
};

/// Turn the adaptation on (default) or off for the whole process.
void set_adaptive_threads(bool on);
bool adaptive_threads();

/// Tasks other than the caller that are runnable right now (from /proc/loadavg; 0 when unknown).
int other_runnable_tasks();

}  // namespace atlas

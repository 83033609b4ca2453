#include "atlas/core/threads.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#if defined(ATLAS_WITH_OPENMP)
#include <omp.h>
#endif

namespace atlas {
namespace {
std::atomic<int> g_adaptive{-1};  // -1: not decided yet (read ATLAS_FIXED_THREADS once)
}  // namespace

void set_adaptive_threads(bool on) { g_adaptive = on ? 1 : 0; }

bool adaptive_threads() {
  int a = g_adaptive.load();
  if (a < 0) {
    const char* env = std::getenv("ATLAS_FIXED_THREADS");
    a = (env && *env && *env != '0') ? 0 : 1;
    int expected = -1;
    g_adaptive.compare_exchange_strong(expected, a);
    a = g_adaptive.load();
  }
  return a == 1;
}

namespace {
// Threads of this process that are runnable now (state R in /proc/self/task/*/stat): the caller,
// and OpenMP workers still spinning after the previous parallel loop.
int own_runnable_tasks() {
  std::error_code ec;
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::FILE* f = std::fopen((e.path() / "stat").c_str(), "r");
    if (!f) continue;
    char buf[512];
    const size_t len = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    buf[len] = 0;
    // "tid (comm) S ...": the state follows the last ')'
    const char* close = std::strrchr(buf, ')');
    if (close && close[1] == ' ' && close[2] == 'R') ++n;
  }
  return std::max(n, 1);
}
}  // namespace

int other_runnable_tasks() {
  // "0.52 0.58 0.59 3/121 4321": the fourth field is runnable / all scheduling entities. Our own
  // runnable threads are counted before and after (a worker may fall asleep in between, and must
  // not pass for another process), and the smallest of three readings 0.2 ms apart is kept (a
  // short-lived process should not take a core away).
  auto runnable = [] {
    std::FILE* f = std::fopen("/proc/loadavg", "r");
    if (!f) return -1;
    double l1, l5, l15;
    int running = 0, total = 0;
    const int n = std::fscanf(f, "%lf %lf %lf %d/%d", &l1, &l5, &l15, &running, &total);
    std::fclose(f);
    return n == 5 ? running : -1;
  };
  const int own_before = own_runnable_tasks();
  int running = -1;
  for (int k = 0; k < 3; ++k) {
    if (k) std::this_thread::sleep_for(std::chrono::microseconds(200));
    const int r = runnable();
    if (r < 0) return 0;
    running = running < 0 ? r : std::min(running, r);
  }
  const int own = std::max(own_before, own_runnable_tasks());
  return std::max(0, running - own);
}

ThreadBudget::ThreadBudget() {
#if defined(ATLAS_WITH_OPENMP)
  previous_ = granted_ = omp_get_max_threads();
  if (omp_in_parallel() || previous_ <= 1 || !adaptive_threads()) return;
  const int idle = omp_get_num_procs() - other_runnable_tasks();
  granted_ = std::clamp(idle, 1, previous_);
  if (std::getenv("ATLAS_DEBUG_THREADS")) std::fprintf(stderr, "ThreadBudget: %d of %d threads (%d other tasks runnable)\n", granted_, previous_, omp_get_num_procs() - idle);
  if (granted_ != previous_) {
    omp_set_num_threads(granted_);
    changed_ = true;
  }
#endif
}

ThreadBudget::~ThreadBudget() {
#if defined(ATLAS_WITH_OPENMP)
  if (changed_) omp_set_num_threads(previous_);
#endif
}

}  // namespace atlas

// Threads under load: `atlas register` on 1 and 2 OpenMP threads, on an idle machine and with
// every core busy with other processes (one spinning process per core): as atlas runs by default
// (core/threads.h: a thread budget from the idle cores; core/process.h: GOMP_SPINCOUNT=300), and
// with the thread count fixed under three wait policies (GOMP_SPINCOUNT=300, libgomp's default
// spinning ~0.3 ms, passive). Prints min and median wall time of R runs and the 2-thread / 1-thread ratios.
// 1- and 2-thread runs alternate. Usage: thread_load [--runs R (13)] [DATA_DIR]   (the elasticMetrics horse pair with its landmarks;
// without the data, two synthetic creatures written by `atlas synth`)
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "atlas/core/process.h"

namespace fs = std::filesystem;

namespace {
double run_once(const std::vector<std::string>& args, const std::vector<std::string>& env) {
  std::fflush(nullptr);  // a child must not inherit (and flush) this process's buffered output
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::unsetenv("OMP_WAIT_POLICY");
    ::unsetenv("GOMP_SPINCOUNT");
    ::unsetenv("ATLAS_KEEP_OPENMP_WAIT");
    ::unsetenv("ATLAS_FIXED_THREADS");
    for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
    std::fprintf(stderr, "thread_load: the command failed\n");
    std::exit(1);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Stat {
  double min, median;
};
Stat stat(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return {t.front(), t[t.size() / 2]};
}
// 1-thread and 2-thread runs interleaved, so that a change of the background load hits both alike
std::pair<Stat, Stat> measure(const std::vector<std::string>& args, const std::vector<std::string>& env1,
                              const std::vector<std::string>& env2, int runs) {
  std::vector<double> t1, t2;
  for (int i = 0; i < runs; ++i) {
    t1.push_back(run_once(args, env1));
    t2.push_back(run_once(args, env2));
  }
  return {stat(t1), stat(t2)};
}
}  // namespace

int main(int argc, char** argv) {
  atlas::init_process(argv);
  int runs = 13;
  std::string data = ATLAS_SHARED_DATA;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else data = a;
  }
  const std::string atlas = std::string(ATLAS_BIN_DIR) + "/atlas";
  std::vector<std::string> cmd;
  std::string what;
  const std::string em = data + "/elasticMetrics_50x99";
  if (fs::is_directory(em)) {
    const std::string lm = std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/elasticMetrics/";
    cmd = {atlas, "register", em + "/horse0_50_99.txt", em + "/horse2_50_99.txt", "--landmarks", lm + "horse0.txt", lm + "horse2.txt"};
    what = "horse0-horse2 with landmarks (elasticMetrics)";
  } else {
    const std::string dir = (fs::temp_directory_path() / "atlas_thread_load").string();
    run_once({atlas, "synth", dir, "--count", "2", "--seed", "3", "--subdivisions", "1"}, {});
    cmd = {atlas, "register", dir + "/creature0.grid.txt", dir + "/creature1.grid.txt"};
    what = "two synthetic creatures";
  }
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("atlas register, %s; %u cores; wall time of %d runs (min / median, s)\n\n", what.c_str(), cores, runs);
  std::printf("| load | policy | 1 thread | 2 threads | 2t/1t (min) | 2t/1t (median) |\n|---|---|---:|---:|---:|---:|\n");
  struct Policy {
    const char* name;
    std::vector<std::string> env;
  };
  const std::vector<Policy> policies = {
      {"atlas (thread budget, GOMP_SPINCOUNT=300)", {}},
      {"fixed threads, GOMP_SPINCOUNT=300", {"ATLAS_FIXED_THREADS=1"}},
      {"fixed threads, libgomp default", {"ATLAS_FIXED_THREADS=1", "ATLAS_KEEP_OPENMP_WAIT=1"}},
      {"fixed threads, passive", {"ATLAS_FIXED_THREADS=1", "OMP_WAIT_POLICY=passive"}}};
  for (int busy = 0; busy < 2; ++busy) {
    std::vector<pid_t> hogs;
    if (busy)
      for (unsigned c = 0; c < cores; ++c) {
        std::fflush(nullptr);
        const pid_t p = fork();
        if (p == 0) {
          volatile unsigned long x = 0;
          for (;;) x = x + 1;
        }
        hogs.push_back(p);
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    for (const Policy& p : policies) {
      auto env1 = p.env, env2 = p.env;
      env1.push_back("OMP_NUM_THREADS=1");
      env2.push_back("OMP_NUM_THREADS=2");
      const auto [s1, s2] = measure(cmd, env1, env2, runs);
      std::printf("| %s | %s | %.3f / %.3f | %.3f / %.3f | %.2f | %.2f |\n", busy ? "all cores busy" : "idle", p.name, s1.min,
                  s1.median, s2.min, s2.median, s2.min / s1.min, s2.median / s1.median);
      std::fflush(stdout);
    }
    for (pid_t h : hogs) {
      kill(h, SIGKILL);
      waitpid(h, nullptr, 0);
    }
  }
  return 0;
}

#pragma once
// Running the atlas program (or any program) from a test: arguments without a shell, extra
// environment, stdout+stderr captured, a wall-clock limit (the child is killed past it) and an
// address-space limit, so that a hang or a runaway allocation is a test failure, not a stuck run.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace atlas::test {

struct ProcessResult {
  int status = -1;        ///< exit status (-1 when killed by a signal)
  int signal = 0;         ///< the signal that ended it (0 when it exited)
  bool timed_out = false; ///< killed for running past the limit
  std::string output;     ///< stdout and stderr together
};

// The sanitizer build runs several times slower (and CI runs it on a busy 2-core machine): the
// default limit grows with it; explicit limits (the kill tests' short ones) are kept as given.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr double kDefaultLimitSeconds = 300;
#else
inline constexpr double kDefaultLimitSeconds = 60;
#endif

struct ProcessLimits {
  double seconds = kDefaultLimitSeconds;  ///< wall-clock limit
  unsigned long long address_bytes = 0;  ///< RLIMIT_AS (0: none)
  std::vector<std::string> env;          ///< NAME=VALUE entries added to the environment
  ProcessLimits() = default;
  // implicit, so that {300} reads as a 300 s limit
  ProcessLimits(double s, unsigned long long bytes = 0, std::vector<std::string> e = {})
      : seconds(s), address_bytes(bytes), env(std::move(e)) {}
};

inline ProcessResult run_process(const std::string& program, const std::vector<std::string>& args,
                                 const ProcessLimits& lim = {}) {
  int fds[2];
  ProcessResult r;
  if (::pipe(fds) != 0) return r;
  const pid_t pid = ::fork();
  if (pid < 0) return r;
  if (pid == 0) {
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::close(fds[1]);
#if !defined(__SANITIZE_ADDRESS__)  // AddressSanitizer reserves terabytes of address space for its shadow
    if (lim.address_bytes) {
      rlimit rl{lim.address_bytes, lim.address_bytes};
      ::setrlimit(RLIMIT_AS, &rl);
    }
#endif
    for (const auto& e : lim.env) ::putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv;
    std::string prog = program;
    argv.push_back(prog.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(prog.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(lim.seconds);
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      r.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    if (r.output.size() < (1u << 20)) r.output.append(buf, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  int st = 0;
  ::waitpid(pid, &st, 0);
  if (WIFEXITED(st)) r.status = WEXITSTATUS(st);
  if (WIFSIGNALED(st)) r.signal = WTERMSIG(st);
  return r;
}

/// The atlas program of this build.
inline std::string atlas_program() { return std::string(ATLAS_BIN_DIR) + "/atlas"; }

inline ProcessResult run_atlas_cli(const std::vector<std::string>& args, const ProcessLimits& lim = {}) {
  return run_process(atlas_program(), args, lim);
}

}  // namespace atlas::test

#pragma once
// Wall time of a whole command, for the "time: ... in all = ..." line the commands print: the
// seconds since the process started (its start-up, the OpenMP re-exec of init_process included)
// and named parts that add up to it, the remainder printed as "other".
#include <chrono>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iomanip>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <unistd.h>
#endif

namespace atlas::app {

/// Seconds from the start of this process to now: Linux /proc/self/stat's start time (clock ticks
/// since boot) against CLOCK_BOOTTIME, so 10 ms resolution; 0 where that is not available.
inline double seconds_since_process_start() {
#if defined(__linux__)
  std::FILE* f = std::fopen("/proc/self/stat", "r");
  if (!f) return 0;
  char buf[4096];
  const size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  buf[n] = 0;
  // fields after the command name (in parentheses, which may hold spaces): state is field 3,
  // starttime field 22
  const char* p = std::strrchr(buf, ')');
  if (!p) return 0;
  std::istringstream in(p + 2);
  std::string field;
  for (int k = 3; k < 22 && in >> field; ++k) {
  }
  unsigned long long start_ticks = 0;
  if (!(in >> start_ticks)) return 0;
  timespec ts{};
  if (clock_gettime(CLOCK_BOOTTIME, &ts) != 0) return 0;
  const double now = ts.tv_sec + 1e-9 * ts.tv_nsec;
  const double d = now - static_cast<double>(start_ticks) / static_cast<double>(sysconf(_SC_CLK_TCK));
  return d > 0 && d < 1e6 ? d : 0;
#else
  return 0;
#endif
}

class CommandClock {
 public:
  CommandClock() : startup_(seconds_since_process_start()), t0_(std::chrono::steady_clock::now()) {}
  /// Seconds since the clock was made (the command's own work).
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  /// The process's start-up before the command began.
  double startup() const { return startup_; }
  /// "  time: T s in all = start-up s + NAME x + ... (other r)": T since the process started.
  std::string line(const std::vector<std::pair<std::string, double>>& parts) const {
    const double total = startup_ + elapsed();
    std::ostringstream os;
    os << std::setprecision(3) << "  time: " << total << " s in all = start-up " << startup_;
    double sum = startup_;
    for (const auto& [name, s] : parts) {
      os << " + " << name << " " << s;
      sum += s;
    }
    os << " (other " << total - sum << ")\n";
    return os.str();
  }

 private:
  double startup_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace atlas::app

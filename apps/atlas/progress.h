#pragma once
// Progress of a long loop on stderr: on a terminal one line rewritten in place (count, rate, ETA);
// otherwise (a log file, a pipe) one line every `interval` seconds and at the end.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace atlas::app {

class Progress {
 public:
  explicit Progress(std::string what, double interval = 5.0)
      : what_(std::move(what)), interval_(interval), tty_(::isatty(2) != 0), t0_(clock::now()), last_(t0_) {}
  // `done` of `total` units finished; `note` is appended (e.g. the iteration).
  void update(int done, int total, const std::string& note = "") {
    const auto now = clock::now();
    const double s = std::chrono::duration<double>(now - t0_).count();
    const bool end = done >= total;
    if (!tty_ && !end && std::chrono::duration<double>(now - last_).count() < interval_) return;
    last_ = now;
    const double rate = s > 0 ? done / s : 0;
    char buf[256];
    if (rate > 0 && !end)
      std::snprintf(buf, sizeof buf, "%s: %d/%d %s(%.2f per s, ETA %.0f s)", what_.c_str(), done, total,
                    note.empty() ? "" : (note + " ").c_str(), rate, (total - done) / rate);
    else
      std::snprintf(buf, sizeof buf, "%s: %d/%d %s(%.1f s)", what_.c_str(), done, total, note.empty() ? "" : (note + " ").c_str(), s);
    std::fprintf(stderr, tty_ ? "\r%-100s" : "%s\n", buf);
    if (tty_ && end) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  using clock = std::chrono::steady_clock;
  std::string what_;
  double interval_;
  bool tty_;
  clock::time_point t0_, last_;
};

}  // namespace atlas::app

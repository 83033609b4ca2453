#include "atlas/core/log.h"

#include <atomic>
#include <iostream>
#include <mutex>

namespace atlas::log {
namespace {
std::atomic<int> g_level{static_cast<int>(Level::Warn)};
std::mutex g_mutex;
std::function<void(Level, std::string_view)> g_sink;
const char* name(Level l) {
  switch (l) {
    case Level::Debug: return "debug";
    case Level::Info: return "info";
    case Level::Warn: return "warning";
    case Level::Error: return "error";
    default: return "";
  }
}
}  // namespace

void set_level(Level l) { g_level = static_cast<int>(l); }
Level level() { return static_cast<Level>(g_level.load()); }
void set_sink(std::function<void(Level, std::string_view)> sink) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_sink = std::move(sink);
}
void write(Level l, std::string_view msg) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_sink) {
    g_sink(l, msg);
  } else {
    std::cerr << "atlas " << name(l) << ": " << msg << '\n';
  }
}

}  // namespace atlas::log

#pragma once
/// A tiny logging surface. The library is silent below the current level (default: Warn);
/// applications may replace the sink (default: stderr). Not called inside OpenMP regions.
#include <functional>
#include <string_view>

namespace atlas::log {

enum class Level { Debug = 0, Info = 1, Warn = 2, Error = 3, Off = 4 };

void set_level(Level level);
Level level();
/// Replace the output sink; pass an empty function to restore the default (stderr).
void set_sink(std::function<void(Level, std::string_view)> sink);

void write(Level level, std::string_view msg);
inline bool enabled(Level l) { return static_cast<int>(l) >= static_cast<int>(level()); }
inline void debug(std::string_view m) { if (enabled(Level::Debug)) write(Level::Debug, m); }
inline void info(std::string_view m) { if (enabled(Level::Info)) write(Level::Info, m); }
inline void warn(std::string_view m) { if (enabled(Level::Warn)) write(Level::Warn, m); }

}  // namespace atlas::log

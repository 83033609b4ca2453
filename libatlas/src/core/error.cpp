#include "atlas/core/error.h"

namespace atlas {

IoError::IoError(const std::string& path, const std::string& problem)
    : Error(path + ": " + problem), path_(path), problem_(problem) {}

namespace detail {
void throw_requirement(const char* file, int line, const std::string& msg) {
  std::string f(file);
  const auto pos = f.find("libatlas/");
  if (pos != std::string::npos) f = f.substr(pos);
  throw InvalidArgument(msg + " (" + f + ":" + std::to_string(line) + ")");
}
}  // namespace detail

}  // namespace atlas

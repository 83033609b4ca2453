#include "atlas/core/error.h"

namespace atlas {

IoError::IoError(const std::string& path, const std::string& problem)
    : Error(path + ": " + problem), path_(path), problem_(problem) {}

namespace detail {
void throw_requirement(const char*, int, const std::string& msg) {
  // the message names the function and the violated condition; users never see source locations
  throw InvalidArgument(msg);
}
}  // namespace detail

}  // namespace atlas

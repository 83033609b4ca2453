#pragma once
/// Exceptions thrown by libatlas, and the always-on ATLAS_REQUIRE check.
/// Contract and input errors throw; expected numerical outcomes (non-convergence) are statuses
/// in result structs instead. Every message names what is wrong (and the file, for IoError).
#include <stdexcept>
#include <string>

namespace atlas {

/// Base of every libatlas exception.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A caller passed arguments that violate a documented precondition.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// A file could not be read or written, or its content is malformed. what() starts with the path.
class IoError : public Error {
 public:
  IoError(const std::string& path, const std::string& problem);
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string path_;
  std::string problem_;
};

/// Non-finite values or a singular system where a finite answer was required.
class NumericalError : public Error {
 public:
  using Error::Error;
};

namespace detail {
[[noreturn]] void throw_requirement(const char* file, int line, const std::string& msg);
}

}  // namespace atlas

/// Always-on cheap precondition check; throws atlas::InvalidArgument with the message (which
/// names the function; no source location, as it may reach a user).
#define ATLAS_REQUIRE(cond, msg)                                  \
  do {                                                            \
    if (!(cond)) ::atlas::detail::throw_requirement(__FILE__, __LINE__, (msg)); \
  } while (0)

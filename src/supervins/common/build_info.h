#pragma once
// What built this binary, for reports that must say what ran: the source's git commit (`git
// describe --always --dirty`, taken when CMake configured the build folder, which it does again
// after every commit or checkout), the build type and the compiler.

#include <string>

namespace supervins {

struct BuildInfo {
  /// e.g. "9ccc95b" or "9ccc95b-dirty" (uncommitted changes at configure time); "unknown" outside git.
  std::string git_describe;
  std::string build_type;      ///< CMAKE_BUILD_TYPE
  std::string compiler;        ///< e.g. "GNU 12.2.0"
  std::string configured_utc;  ///< when CMake wrote this, ISO 8601
};

BuildInfo buildInfo();

}  // namespace supervins

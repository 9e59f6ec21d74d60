#pragma once
// What built this binary, for reports that must say what ran: the source's git commit (`git
// describe --always --dirty`, taken at build time), the build type and the compiler.

#include <string>

namespace supervins {

struct BuildInfo {
  /// e.g. "9ccc95b" or "9ccc95b-dirty" (uncommitted changes when it was built); "unknown" outside git.
  std::string git_describe;
  std::string build_type;  ///< CMAKE_BUILD_TYPE
  std::string compiler;    ///< e.g. "GNU 12.2.0"
};

BuildInfo buildInfo();

}  // namespace supervins

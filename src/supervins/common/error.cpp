#include "supervins/common/error.h"

#include <fmt/format.h>

namespace supervins {

namespace {
std::string locate(const std::string& file, std::size_t line, const std::string& what) {
  if (line == 0) return fmt::format("{}: {}", file, what);
  return fmt::format("{}:{}: {}", file, line, what);
}
}  // namespace

InputError::InputError(const std::string& file, std::size_t line, const std::string& what)
    : std::runtime_error(locate(file, line, what)) {}

ConfigError::ConfigError(const std::string& file, const std::string& key, const std::string& what)
    : std::runtime_error(fmt::format("{}: key '{}': {}", file, key, what)) {}

}  // namespace supervins

#include "supervins/common/bounds.h"

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

namespace {

std::string suffix(std::string_view unit) {
  return unit.empty() ? std::string() : fmt::format(" {}", unit);
}

std::string reason(std::string_view why) {
  return why.empty() ? std::string() : fmt::format(" ({})", why);
}

}  // namespace

void requireWithin(const std::string& source, const std::string& key, double value, double lo, double hi,
                   std::string_view unit, std::string_view why) {
  if (within(value, lo, hi)) return;
  throw ConfigError(source, key,
                    fmt::format("must be within [{}, {}]{}, found {}{}", lo, hi, suffix(unit), value, reason(why)));
}

void requireWithin(const std::string& source, const std::string& key, int value, int lo, int hi, std::string_view unit,
                   std::string_view why) {
  if (value >= lo && value <= hi) return;
  throw ConfigError(source, key,
                    fmt::format("must be within [{}, {}]{}, found {}{}", lo, hi, suffix(unit), value, reason(why)));
}

void requirePositiveAtMost(const std::string& source, const std::string& key, double value, double hi,
                           std::string_view unit, std::string_view why) {
  if (value > 0.0 && value <= hi) return;
  throw ConfigError(source, key,
                    fmt::format("must be positive and at most {}{}, found {}{}", hi, suffix(unit), value, reason(why)));
}

}  // namespace supervins

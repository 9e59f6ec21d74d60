#pragma once
// Plausibility bounds on configuration and calibration values. A value outside the range a real
// sensor or a working setting can have is refused with a ConfigError naming the file, the key and
// the bound, instead of running on (a hang, an overflow, a silently wrong trajectory).
//
// The checks are written as !(lo <= x && x <= hi) so that NaN, which compares false with
// everything, is refused too; +-inf falls outside every finite range.

#include <string>
#include <string_view>

namespace supervins {

/// lo <= value <= hi; false for NaN.
inline bool within(double value, double lo, double hi) {
  return value >= lo && value <= hi;
}

/// Throws ConfigError(source, key, "must be within [lo, hi] <unit>, found <value>[ (<why>)]")
/// unless lo <= value <= hi. `why` says where the bound comes from, when that is not obvious.
void requireWithin(const std::string& source, const std::string& key, double value, double lo, double hi,
                   std::string_view unit = {}, std::string_view why = {});
/// The same for integers (counts, sizes). Pass all three as int: mixing int and double
/// arguments is ambiguous between the two overloads on purpose.
void requireWithin(const std::string& source, const std::string& key, int value, int lo, int hi,
                   std::string_view unit = {}, std::string_view why = {});

/// 0 < value <= hi (a positive quantity with an upper plausibility bound); NaN is refused.
void requirePositiveAtMost(const std::string& source, const std::string& key, double value, double hi,
                           std::string_view unit = {}, std::string_view why = {});

}  // namespace supervins

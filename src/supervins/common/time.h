#pragma once
// Time stamps are integer nanoseconds everywhere in data (as EuRoC stores them); seconds as
// double appear only at the output edge. Text conversions are exact in both directions, so a
// trajectory written and read back keeps every nanosecond.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace supervins {

using TimestampNs = std::int64_t;

constexpr TimestampNs kNsPerSecond = 1'000'000'000;

inline double toSeconds(TimestampNs t) {
  return static_cast<double>(t) * 1e-9;
}
/// Rounds to the nearest nanosecond.
TimestampNs fromSeconds(double seconds);

/// "1403715273.262142976" for 1403715273262142976 ns: nine decimals, exact.
std::string formatSeconds(TimestampNs t);

/// Parses a decimal number of seconds ("1403715273.262142976", "12", "-0.5", "1.3e9") into
/// nanoseconds. Plain decimals are parsed exactly (digits beyond the ninth decimal are rounded);
/// exponent forms go through double. Returns nullopt for anything that is not a number.
std::optional<TimestampNs> parseSeconds(std::string_view text);

}  // namespace supervins

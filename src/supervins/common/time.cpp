#include "supervins/common/time.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace supervins {

TimestampNs fromSeconds(double seconds) {
  return static_cast<TimestampNs>(std::llround(seconds * 1e9));
}

std::string formatSeconds(TimestampNs t) {
  const bool negative = t < 0;
  // Work in unsigned to keep INT64_MIN well defined.
  const std::uint64_t magnitude = negative ? (~static_cast<std::uint64_t>(t) + 1) : static_cast<std::uint64_t>(t);
  return fmt::format("{}{}.{:09d}", negative ? "-" : "", magnitude / 1'000'000'000ULL, magnitude % 1'000'000'000ULL);
}

std::optional<TimestampNs> parseSeconds(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  if (text.empty()) return std::nullopt;

  if (text.find_first_of("eE") != std::string_view::npos) {
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
    if (std::abs(value) > 9.2e9) return std::nullopt;
    return fromSeconds(value);
  }

  std::size_t i = 0;
  bool negative = false;
  if (text[i] == '+' || text[i] == '-') {
    negative = text[i] == '-';
    ++i;
  }
  std::int64_t whole = 0;
  std::size_t whole_digits = 0;
  for (; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i, ++whole_digits) {
    if (whole > (std::numeric_limits<std::int64_t>::max() / kNsPerSecond) / 10) return std::nullopt;
    whole = whole * 10 + (text[i] - '0');
  }
  std::int64_t fraction = 0;
  std::size_t fraction_digits = 0;
  bool round_up = false;
  if (i < text.size() && text[i] == '.') {
    ++i;
    for (; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i, ++fraction_digits) {
      if (fraction_digits < 9) {
        fraction = fraction * 10 + (text[i] - '0');
      } else if (fraction_digits == 9) {
        round_up = text[i] >= '5';
      }
    }
  }
  if (i != text.size() || whole_digits + fraction_digits == 0) return std::nullopt;
  for (std::size_t d = fraction_digits; d < 9; ++d) fraction *= 10;
  std::int64_t ns = whole * kNsPerSecond + fraction + (round_up ? 1 : 0);
  return negative ? -ns : ns;
}

}  // namespace supervins

#include "supervins/common/option_table.h"

#include <algorithm>
#include <cctype>

namespace supervins {

namespace {

std::string lower(const std::string& s) {
  std::string out = s;
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

bool Bounds::contains(double v) const {
  if (std::isnan(v)) return false;
  if (or_zero && v == 0.0) return true;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  if (odd && std::fmod(std::abs(v), 2.0) != 1.0) return false;
  return true;
}

std::string Bounds::text() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  std::string interval;
  if (has_lo && has_hi)
    interval = fmt::format("{}{}, {}{}", lo_open ? "(" : "[", formatOptionNumber(lo), formatOptionNumber(hi),
                           hi_open ? ")" : "]");
  else if (has_lo)
    interval = fmt::format("{} {}", lo_open ? ">" : ">=", formatOptionNumber(lo));
  else if (has_hi)
    interval = fmt::format("{} {}", hi_open ? "<" : "<=", formatOptionNumber(hi));
  if (odd) interval = interval.empty() ? "odd" : "odd, " + interval;
  return or_zero ? "0 or " + interval : interval;
}

std::string Bounds::refusal(double v, const std::string& unit) const {
  const std::string u = unit.empty() ? "" : " " + unit;
  const std::string found = formatOptionNumber(v);
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  const std::string prefix = std::string(or_zero ? "must be 0 or " : "must be ") + (odd ? "odd and " : "");
  if (has_lo && has_hi)
    return fmt::format("{}within {}{}{}{}, found {}", prefix, lo_open ? "(" : "[", formatOptionNumber(lo),
                       fmt::format(", {}{}", formatOptionNumber(hi), hi_open ? ")" : "]"), u, found);
  if (has_lo && lo == 0.0 && lo_open) return fmt::format("{}positive (> 0{}), found {}", prefix, u, found);
  if (has_lo) return fmt::format("{}{} {}{}, found {}", prefix, lo_open ? "above" : "at least", formatOptionNumber(lo), u, found);
  if (has_hi) return fmt::format("{}{} {}{}, found {}", prefix, hi_open ? "below" : "at most", formatOptionNumber(hi), u, found);
  return fmt::format("must be a number, found {}", found);
}

std::string formatOptionNumber(double v) {
  return fmt::format("{}", v);
}

std::string closestKey(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  const std::string k = lower(key);
  for (const std::string& candidate : known) {
    const std::size_t d = editDistance(k, lower(candidate));
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  const std::size_t limit = std::min<std::size_t>(4, std::max<std::size_t>(1, key.size() / 3));
  return best_distance <= limit ? best : std::string();
}

bool readSwitch(const YamlFile& yaml, const std::string& key) {
  const std::string text = yaml.getString(key);
  if (text == "1" || text == "true" || text == "True") return true;
  if (text == "0" || text == "false" || text == "False") return false;
  yaml.fail(key, fmt::format("expected 0 or 1, found '{}'", text));
}

std::string resolveConfigPath(const YamlFile& yaml, const std::string& value) {
  const std::filesystem::path p(value);
  return (p.is_absolute() ? p : std::filesystem::path(yaml.path()).parent_path() / p).string();
}

std::string formatOptionValues(const std::vector<OptionValue>& values) {
  std::size_t width = 0;
  // Aligned up to 48 columns; a longer line (a matrix) keeps its comment right after it.
  for (const auto& v : values) width = std::max(width, std::min<std::size_t>(48, v.key.size() + v.value.size() + 2));
  std::string out;
  for (const auto& v : values) {
    std::string line = fmt::format("{}: {}", v.key, v.value);
    line.resize(std::max(line.size(), width), ' ');
    std::string note = v.source;
    if (!v.unit.empty()) note += "; " + v.unit;
    if (!v.bounds.empty()) note += "; " + v.bounds;
    if (!v.doc.empty()) note += " -- " + v.doc;
    out += fmt::format("{}  # {}\n", line, note);
  }
  return out;
}

}  // namespace supervins

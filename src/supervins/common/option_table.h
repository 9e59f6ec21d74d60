#pragma once
// One declarative table of config keys per options struct: each row names the key, its type,
// default, unit, bounds and meaning, and how to reach the field. The same rows read a config
// file (YamlFile), check the values (a value out of bounds is a ConfigError naming the file, the
// key and the bound), list the effective configuration with the source of each value (file or
// default) and tell a reader which keys exist, so that an unknown key can be reported with the
// closest known one. Adding an option is one row; nothing else lists the keys.
//
//   OptionTable<Settings> t;
//   t.number("max_cnt", SV_FIELD(max_cnt), Bounds::closed(1, 10000), "",
//            "features tracked per image").required();

#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"

/// A row's `field`: the generic accessor of a member (const for printing and checking, mutable for
/// reading), e.g. SV_FIELD(init.min_parallax_px).
#define SV_FIELD(member) [](auto& c) -> auto& { return c.member; }

namespace supervins {

/// The interval a number must lie in; open or closed at each end, optionally odd (window sizes).
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool odd = false;
  bool or_zero = false;  ///< 0 is allowed besides the interval ("0 = off")

  static Bounds any() { return {}; }
  static Bounds closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Bounds atLeast(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
  static Bounds positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Bounds positiveAtMost(double hi) { return {0.0, hi, true, false}; }
  static Bounds nonNegative() { return atLeast(0.0); }
  Bounds& oddOnly() {
    odd = true;
    return *this;
  }
  Bounds& orZero() {
    or_zero = true;
    return *this;
  }

  bool contains(double v) const;
  /// "[1, 10000]", "(0, 100]", "> 0", ">= 0", "odd, [3, 101]", "0 or [64, 16384]"; empty for any().
  std::string text() const;
  /// The refusal: "must be within [lo, hi] unit, found v" (and the variants for open ends).
  std::string refusal(double v, const std::string& unit) const;
};

/// One value of the effective configuration.
struct OptionValue {
  std::string key;
  std::string value;
  std::string source;  ///< "file", "default", or where else it came from ("dataset", "--mono")
  std::string unit;
  std::string bounds;
  std::string doc;
};

/// Which keys of a file a table read (key -> "file"); the others keep their defaults.
using OptionSources = std::map<std::string, std::string>;

/// The known key closest to `key` by edit distance (case-insensitive), when it is close enough to
/// be a typing error of it (at most a third of its length, and at most 4 edits); empty otherwise.
std::string closestKey(const std::string& key, const std::vector<std::string>& known);

/// `flag`: VINS writes switches as 0 / 1; YAML's true / false are accepted too.
bool readSwitch(const YamlFile& yaml, const std::string& key);

/// A path value, relative to the config file's folder unless absolute.
std::string resolveConfigPath(const YamlFile& yaml, const std::string& value);

std::string formatOptionNumber(double v);

template <typename Struct>
class OptionTable {
 public:
  struct Row {
    std::string key;
    std::string type;  ///< int, double, flag, string, path, or "a|b|c" for a choice
    std::string unit;
    Bounds bounds;
    std::string doc;
    bool required = false;
    std::function<void(const YamlFile&, Struct&)> read;
    std::function<std::string(const Struct&)> format;
    /// The refusal for a value out of bounds; nullopt when it is fine.
    std::function<std::optional<std::string>(const Struct&)> check;

    Row(std::string key_, std::string type_, std::string unit_, Bounds bounds_, std::string doc_, bool required_ = false)
        : key(std::move(key_)),
          type(std::move(type_)),
          unit(std::move(unit_)),
          bounds(bounds_),
          doc(std::move(doc_)),
          required(required_) {}
  };

  /// A row's extra properties, set after adding it.
  class RowRef {
   public:
    explicit RowRef(Row& row) : row_(row) {}
    RowRef& required() {
      row_.required = true;
      return *this;
    }

   private:
    Row& row_;
  };

  /// An int or double field. `field` is a generic lambda returning a reference to the member.
  template <typename Field>
  RowRef number(std::string key, Field field, Bounds bounds, std::string unit, std::string doc) {
    using T = std::decay_t<decltype(field(std::declval<Struct&>()))>;
    static_assert(std::is_same_v<T, int> || std::is_same_v<T, double>, "number() takes int or double fields");
    Row row(std::move(key), std::is_same_v<T, int> ? "int" : "double", std::move(unit), bounds, std::move(doc));
    const std::string k = row.key;
    row.read = [k, field](const YamlFile& yaml, Struct& s) {
      if constexpr (std::is_same_v<T, int>)
        field(s) = yaml.getInt(k);
      else
        field(s) = yaml.getDouble(k);
    };
    row.format = [field](const Struct& s) { return formatOptionNumber(field(s)); };
    row.check = [bounds, unit = row.unit, field](const Struct& s) -> std::optional<std::string> {
      const double v = field(s);
      if (bounds.contains(v)) return std::nullopt;
      return bounds.refusal(v, unit);
    };
    return add(std::move(row));
  }

  /// A 0 / 1 switch.
  template <typename Field>
  RowRef flag(std::string key, Field field, std::string doc) {
    Row row(std::move(key), "flag", "", Bounds::any(), std::move(doc));
    const std::string k = row.key;
    row.read = [k, field](const YamlFile& yaml, Struct& s) { field(s) = readSwitch(yaml, k); };
    row.format = [field](const Struct& s) { return std::string(field(s) ? "1" : "0"); };
    return add(std::move(row));
  }

  /// A string; a path (`is_path`) is resolved against the config file's folder.
  template <typename Field>
  RowRef text(std::string key, Field field, std::string doc, bool is_path = false) {
    Row row(std::move(key), is_path ? "path" : "string", "", Bounds::any(), std::move(doc));
    const std::string k = row.key;
    row.read = [k, field, is_path](const YamlFile& yaml, Struct& s) {
      const std::string v = yaml.getString(k);
      field(s) = is_path && !v.empty() ? resolveConfigPath(yaml, v) : v;
    };
    row.format = [field](const Struct& s) {
      const std::string& v = field(s);
      return v.empty() ? std::string("\"\"") : v;
    };
    return add(std::move(row));
  }

  /// One of a few names, each standing for a value of the field (an enum, or the string itself).
  template <typename Field, typename Value>
  RowRef choice(std::string key, Field field, std::vector<std::pair<std::string, Value>> names, std::string doc) {
    std::string type;
    std::string listed;
    for (std::size_t i = 0; i < names.size(); ++i) {
      type += (i == 0 ? "" : "|") + names[i].first;
      listed += (i == 0 ? "" : (i + 1 == names.size() ? " or " : ", ")) + names[i].first;
    }
    Row row(std::move(key), type, "", Bounds::any(), std::move(doc));
    const std::string k = row.key;
    row.read = [k, field, names, listed](const YamlFile& yaml, Struct& s) {
      const std::string v = yaml.getString(k);
      for (const auto& [name, value] : names)
        if (v == name) {
          field(s) = value;
          return;
        }
      yaml.fail(k, fmt::format("must be {}, found '{}'", listed, v));
    };
    row.format = [field, names](const Struct& s) {
      for (const auto& [name, value] : names)
        if (field(s) == value) return name;
      return std::string("?");
    };
    row.check = [field, names, listed](const Struct& s) -> std::optional<std::string> {
      for (const auto& [name, value] : names)
        if (field(s) == value) return std::nullopt;
      return fmt::format("must be {}", listed);
    };
    return add(std::move(row));
  }

  /// Rows of another table for a member struct (`field` returns it), with their keys as they are.
  template <typename Field, typename Member>
  void include(const OptionTable<Member>& other, Field field) {
    for (const auto& r : other.rows()) {
      Row row(r.key, r.type, r.unit, r.bounds, r.doc, r.required);
      if (r.read) row.read = [read = r.read, field](const YamlFile& yaml, Struct& s) { read(yaml, field(s)); };
      if (r.format) row.format = [f = r.format, field](const Struct& s) { return f(field(s)); };
      if (r.check) row.check = [c = r.check, field](const Struct& s) { return c(field(s)); };
      add(std::move(row));
    }
  }

  const std::vector<Row>& rows() const { return rows_; }

  std::vector<std::string> keys() const {
    std::vector<std::string> out;
    for (const auto& r : rows_) out.push_back(r.key);
    return out;
  }

  /// Reads every key `yaml` has into `s` (the others keep their values in `s`); a required key
  /// that is missing, a value of the wrong type or out of bounds is a ConfigError naming the
  /// file and the key. Returns the keys read.
  OptionSources read(const YamlFile& yaml, Struct& s) const {
    OptionSources sources;
    for (const auto& r : rows_) {
      if (!yaml.has(r.key)) {
        if (r.required) yaml.fail(r.key, "missing");
        continue;
      }
      r.read(yaml, s);
      sources[r.key] = "file";
      if (r.check)
        if (const auto refusal = r.check(s)) yaml.fail(r.key, *refusal);
    }
    return sources;
  }

  /// Throws ConfigError(source, key, bound) for the first value out of bounds.
  void check(const Struct& s, const std::string& source) const {
    for (const auto& r : rows_)
      if (r.check)
        if (const auto refusal = r.check(s)) throw ConfigError(source, r.key, *refusal);
  }

  /// Every key with its value in `s` and where it came from (`sources`, else "default").
  std::vector<OptionValue> values(const Struct& s, const OptionSources& sources) const {
    std::vector<OptionValue> out;
    for (const auto& r : rows_) {
      const auto it = sources.find(r.key);
      // A switch or a choice lists its values where a number gives its bounds.
      std::string bounds = r.bounds.text();
      if (r.type == "flag") bounds = "0|1";
      if (r.type.find('|') != std::string::npos) bounds = r.type;
      out.push_back({r.key, r.format(s), it == sources.end() ? "default" : it->second, r.unit, bounds, r.doc});
    }
    return out;
  }

 private:
  RowRef add(Row row) {
    for (const auto& r : rows_)
      if (r.key == row.key) throw std::logic_error("option table: key '" + row.key + "' twice");
    rows_.push_back(std::move(row));
    return RowRef(rows_.back());
  }

  std::vector<Row> rows_;
};

/// The effective configuration as a YAML file would set it: `key: value  # source; unit; bounds
/// -- meaning`,
/// one line per key, in the order given (a `%YAML:1.0` file with these lines loads as it printed).
std::string formatOptionValues(const std::vector<OptionValue>& values);

}  // namespace supervins

#include "supervins/common/yaml_file.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

namespace {

// OpenCV writes "%YAML:1.0", which is not a valid YAML directive; drop it (and any other
// directive) so that yaml-cpp reads the rest as a plain document.
std::string dropOpenCvDirective(std::string text) {
  std::size_t pos = 0;
  while (pos < text.size() && text[pos] == '%') {
    const std::size_t eol = text.find('\n', pos);
    const std::size_t end = eol == std::string::npos ? text.size() : eol;
    text.replace(pos, end - pos, std::string(end - pos, ' '));
    pos = eol == std::string::npos ? text.size() : eol + 1;
  }
  // "---" after the directive is optional; yaml-cpp accepts it either way.
  return text;
}

// yaml-cpp keeps every entry of a map with a repeated key and a lookup returns one of them, so
// a config that sets a key twice would silently use one value. Refuse it, naming both lines.
void rejectDuplicateKeys(const YAML::Node& node, const std::string& path) {
  if (node.IsSequence()) {
    for (const auto& item : node) rejectDuplicateKeys(item, path);
    return;
  }
  if (!node.IsMap()) return;
  std::unordered_map<std::string, int> first_line;
  for (const auto& entry : node) {
    if (entry.first.IsScalar()) {
      const int line = entry.first.Mark().line + 1;
      const auto [it, inserted] = first_line.emplace(entry.first.Scalar(), line);
      if (!inserted)
        throw InputError(path, static_cast<std::size_t>(line),
                         fmt::format("key '{}' is set twice (first on line {})", entry.first.Scalar(), it->second));
    }
    rejectDuplicateKeys(entry.second, path);
  }
}

}  // namespace

YamlFile::YamlFile(const std::filesystem::path& path) : path_(path.string()) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw ConfigError(path_, "-", "file does not exist");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path_, "-", "cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  parse(buffer.str());
}

YamlFile YamlFile::fromText(const std::string& text, const std::string& name) {
  YamlFile yaml;
  yaml.path_ = name;
  yaml.parse(text);
  return yaml;
}

void YamlFile::parse(const std::string& text) {
  try {
    root_ = YAML::Load(dropOpenCvDirective(text));
  } catch (const YAML::Exception& e) {
    throw InputError(path_, static_cast<std::size_t>(e.mark.line + 1), fmt::format("YAML syntax error: {}", e.msg));
  }
  if (!root_.IsMap()) throw InputError(path_, 0, "expected a YAML map at the top level");
  rejectDuplicateKeys(root_, path_);
}

bool YamlFile::has(const std::string& key) const {
  return root_[key].IsDefined() && !root_[key].IsNull();
}

void YamlFile::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(path_, key, what);
}

YAML::Node YamlFile::require(const std::string& key) const {
  const YAML::Node node = root_[key];
  // Const lookups of absent keys give invalid nodes whose queries throw; test IsDefined first.
  if (!node.IsDefined() || node.IsNull()) fail(key, "missing");
  return node;
}

double YamlFile::getDouble(const std::string& key) const {
  const YAML::Node node = require(key);
  if (!node.IsScalar()) fail(key, "expected a number");
  try {
    const double value = node.as<double>();
    if (!std::isfinite(value)) fail(key, "value is not finite");
    return value;
  } catch (const YAML::Exception&) {
    fail(key, fmt::format("'{}' is not a number", node.Scalar()));
  }
}

int YamlFile::getInt(const std::string& key) const {
  const YAML::Node node = require(key);
  if (!node.IsScalar()) fail(key, "expected an integer");
  try {
    return node.as<int>();
  } catch (const YAML::Exception&) {
    fail(key, fmt::format("'{}' is not an integer", node.Scalar()));
  }
}

std::string YamlFile::getString(const std::string& key) const {
  const YAML::Node node = require(key);
  if (!node.IsScalar()) fail(key, "expected a string");
  return node.Scalar();
}

std::vector<double> YamlFile::getDoubles(const std::string& key, std::optional<std::size_t> expected_size) const {
  const YAML::Node node = require(key);
  if (!node.IsSequence()) fail(key, "expected a list of numbers");
  std::vector<double> values;
  values.reserve(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) {
    try {
      values.push_back(node[i].as<double>());
    } catch (const YAML::Exception&) {
      fail(key, fmt::format("element {} is not a number", i));
    }
    if (!std::isfinite(values.back())) fail(key, fmt::format("element {} is not finite", i));
  }
  if (expected_size && values.size() != *expected_size)
    fail(key, fmt::format("expected {} values, found {}", *expected_size, values.size()));
  return values;
}

Eigen::MatrixXd YamlFile::getMatrix(const std::string& key, int rows, int cols) const {
  try {
    return readMatrix(key, rows, cols);
  } catch (const YAML::Exception& e) {
    fail(key, fmt::format("malformed matrix: {}", e.what()));
  }
}

Eigen::MatrixXd YamlFile::readMatrix(const std::string& key, int rows, int cols) const {
  const YAML::Node node = require(key);
  if (!node.IsMap()) fail(key, "expected a matrix {rows, cols, data}");
  int r = 0;
  int c = 0;
  try {
    r = node["rows"].as<int>();
    c = node["cols"].as<int>();
  } catch (const YAML::Exception&) {
    fail(key, "matrix needs integer 'rows' and 'cols'");
  }
  if (r != rows || c != cols) fail(key, fmt::format("expected a {}x{} matrix, found {}x{}", rows, cols, r, c));
  const YAML::Node data = node["data"];
  if (!data.IsDefined() || !data.IsSequence()) fail(key, "matrix 'data' must be a list");
  if (data.size() != static_cast<std::size_t>(rows * cols))
    fail(key, fmt::format("matrix 'data' has {} values, expected {}", data.size(), rows * cols));
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows * cols; ++i) {
    double v = 0.0;
    try {
      v = data[static_cast<std::size_t>(i)].as<double>();
    } catch (const YAML::Exception&) {
      fail(key, fmt::format("matrix element {} is not a number", i));
    }
    if (!std::isfinite(v)) fail(key, fmt::format("matrix element {} is not finite", i));
    m(i / cols, i % cols) = v;
  }
  return m;
}

}  // namespace supervins

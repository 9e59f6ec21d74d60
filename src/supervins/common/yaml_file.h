#pragma once
// YAML files as the field writes them: EuRoC sensor.yaml and VINS-Fusion/SuperVINS configs
// start with OpenCV's "%YAML:1.0" directive (which yaml-cpp rejects) and store matrices as
// `!!opencv-matrix {rows, cols, dt, data}` or as `{rows, cols, data}` (EuRoC's T_BS).
// Typed getters throw ConfigError naming the file and the key.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

namespace supervins {

class YamlFile {
 public:
  /// Throws ConfigError for a missing file or a YAML syntax error (with its line).
  explicit YamlFile(const std::filesystem::path& path);
  /// YAML held in memory (e.g. a sensor.yaml a bag carries); `name` stands for the file in
  /// messages. Throws InputError for a syntax error.
  static YamlFile fromText(const std::string& text, const std::string& name);

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }
  bool has(const std::string& key) const;

  double getDouble(const std::string& key) const;
  int getInt(const std::string& key) const;
  std::string getString(const std::string& key) const;
  std::vector<double> getDoubles(const std::string& key, std::optional<std::size_t> expected_size = {}) const;
  /// A rows x cols matrix stored as a {rows, cols, data} map (EuRoC / OpenCV style).
  Eigen::MatrixXd getMatrix(const std::string& key, int rows, int cols) const;

  double getDouble(const std::string& key, double fallback) const { return has(key) ? getDouble(key) : fallback; }
  int getInt(const std::string& key, int fallback) const { return has(key) ? getInt(key) : fallback; }
  std::string getString(const std::string& key, const std::string& fallback) const {
    return has(key) ? getString(key) : fallback;
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  YamlFile() = default;
  void parse(const std::string& text);
  YAML::Node require(const std::string& key) const;
  Eigen::MatrixXd readMatrix(const std::string& key, int rows, int cols) const;

  std::string path_;
  YAML::Node root_;
};

}  // namespace supervins

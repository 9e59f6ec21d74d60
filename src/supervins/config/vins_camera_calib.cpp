#include "supervins/config/vins_camera_calib.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/yaml_file.h"

namespace supervins {

namespace {

// A number inside one of the nested maps (`distortion_parameters: {k1: ...}`).
double nestedNumber(const YamlFile& yaml, const std::string& group, const std::string& name) {
  const std::string key = group + "." + name;
  const YAML::Node map = yaml.root()[group];
  if (!map.IsDefined() || map.IsNull()) yaml.fail(group, "missing");
  if (!map.IsMap()) yaml.fail(group, "expected a map of named parameters");
  const YAML::Node node = map[name];
  if (!node.IsDefined() || node.IsNull()) yaml.fail(key, "missing");
  if (!node.IsScalar()) yaml.fail(key, "expected a number");
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    yaml.fail(key, fmt::format("'{}' is not a number", node.Scalar()));
  }
  if (!std::isfinite(value)) yaml.fail(key, "value is not finite");
  return value;
}

int positiveSize(const YamlFile& yaml, const std::string& key) {
  const int v = yaml.getInt(key);
  if (v < 1) yaml.fail(key, fmt::format("must be a positive number of pixels, found {}", v));
  return v;
}

}  // namespace

CameraCalibration readVinsCameraCalib(const std::filesystem::path& path) {
  const YamlFile yaml(path);
  CameraCalibration c;
  const std::string model = yaml.getString("model_type");
  c.width = positiveSize(yaml, "image_width");
  c.height = positiveSize(yaml, "image_height");
  c.camera_model = "pinhole";
  if (model == "PINHOLE") {
    c.distortion_model = "radial-tangential";
    c.distortion = {
        nestedNumber(yaml, "distortion_parameters", "k1"), nestedNumber(yaml, "distortion_parameters", "k2"),
        nestedNumber(yaml, "distortion_parameters", "p1"), nestedNumber(yaml, "distortion_parameters", "p2")};
    c.intrinsics = {
        nestedNumber(yaml, "projection_parameters", "fx"), nestedNumber(yaml, "projection_parameters", "fy"),
        nestedNumber(yaml, "projection_parameters", "cx"), nestedNumber(yaml, "projection_parameters", "cy")};
  } else if (model == "KANNALA_BRANDT") {
    c.distortion_model = "equidistant";
    c.distortion = {
        nestedNumber(yaml, "projection_parameters", "k2"), nestedNumber(yaml, "projection_parameters", "k3"),
        nestedNumber(yaml, "projection_parameters", "k4"), nestedNumber(yaml, "projection_parameters", "k5")};
    c.intrinsics = {
        nestedNumber(yaml, "projection_parameters", "mu"), nestedNumber(yaml, "projection_parameters", "mv"),
        nestedNumber(yaml, "projection_parameters", "u0"), nestedNumber(yaml, "projection_parameters", "v0")};
  } else {
    yaml.fail("model_type", fmt::format("unknown camera model '{}' (supported: PINHOLE, KANNALA_BRANDT)", model));
  }
  if (!(c.intrinsics[0] > 0.0 && c.intrinsics[1] > 0.0))
    yaml.fail("projection_parameters", "focal lengths must be positive");
  return c;
}

}  // namespace supervins

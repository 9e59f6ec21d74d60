#include "supervins/config/vins_camera_calib.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/yaml_file.h"
#include "supervins/io/camera_calibration_check.h"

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

int imageSize(const YamlFile& yaml, const std::string& key) {
  const int v = yaml.getInt(key);
  if (v < 1 || v > kMaxImageSide)
    yaml.fail(key, fmt::format("must be a number of pixels within [1, {}], found {}", kMaxImageSide, v));
  return v;
}

// The key of the calibration file that holds a field, for the model read.
std::string vinsCalibKey(const CalibrationProblem& problem, bool kannala_brandt) {
  using Field = CalibrationProblem::Field;
  const char* group = "projection_parameters";
  switch (problem.field) {
    case Field::kWidth:
      return "image_width";
    case Field::kHeight:
      return "image_height";
    case Field::kFocalX:
      return fmt::format("{}.{}", group, kannala_brandt ? "mu" : "fx");
    case Field::kFocalY:
      return fmt::format("{}.{}", group, kannala_brandt ? "mv" : "fy");
    case Field::kCentreX:
      return fmt::format("{}.{}", group, kannala_brandt ? "u0" : "cx");
    case Field::kCentreY:
      return fmt::format("{}.{}", group, kannala_brandt ? "v0" : "cy");
    case Field::kDistortion:
      break;
    case Field::kRate:
      return "rate_hz";
  }
  const char* distortion_group = kannala_brandt ? "projection_parameters" : "distortion_parameters";
  if (!problem.coefficient) return distortion_group;
  static const char* const kRadtan[] = {"k1", "k2", "p1", "p2"};
  static const char* const kKannalaBrandt[] = {"k2", "k3", "k4", "k5"};
  const char* const* names = kannala_brandt ? kKannalaBrandt : kRadtan;
  const std::string name = names[static_cast<std::size_t>(problem.coefficient.value_or(0) % 4)];
  return fmt::format("{}.{}", distortion_group, name);
}

}  // namespace

CameraCalibration readVinsCameraCalib(const std::filesystem::path& path) {
  const YamlFile yaml(path);
  CameraCalibration c;
  const std::string model = yaml.getString("model_type");
  c.width = imageSize(yaml, "image_width");
  c.height = imageSize(yaml, "image_height");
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
  // The file has no rate (the dataset's sensor.yaml gives it).
  if (const auto problem = findCalibrationProblem(c, false))
    yaml.fail(vinsCalibKey(*problem, model == "KANNALA_BRANDT"), problem->what);
  return c;
}

}  // namespace supervins

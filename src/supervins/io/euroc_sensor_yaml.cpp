#include "supervins/io/euroc_sensor_yaml.h"

#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "supervins/common/bounds.h"
#include "supervins/common/yaml_file.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/camera_calibration_check.h"

namespace supervins {

namespace {

double positive(const YamlFile& yaml, const std::string& key) {
  const double v = yaml.getDouble(key);
  if (!(v > 0.0)) yaml.fail(key, fmt::format("must be positive, found {}", v));
  return v;
}

// IMU noise densities [unit / sqrt(Hz)] and random walks: positive, and at most 1 in SI units.
// Consumer MEMS IMUs have accelerometer densities ~1e-3 m/s^2/sqrt(Hz) and gyroscope densities
// ~1e-4 rad/s/sqrt(Hz) (EuRoC's ADIS16448: 2e-3 and 1.7e-4); 1 is hundreds of times the worst
// datasheet, at which the IMU would carry no information (1 rad/s of noise at 1 Hz).
double noiseDensity(const YamlFile& yaml, const std::string& key, const char* unit) {
  const double v = yaml.getDouble(key);
  requirePositiveAtMost(yaml.path(), key, v, 1.0, unit);
  return v;
}

// The sensor.yaml key that holds a calibration field.
const char* sensorYamlKey(CalibrationProblem::Field field) {
  switch (field) {
    case CalibrationProblem::Field::kWidth:
    case CalibrationProblem::Field::kHeight:
      return "resolution";
    case CalibrationProblem::Field::kFocalX:
    case CalibrationProblem::Field::kFocalY:
    case CalibrationProblem::Field::kCentreX:
    case CalibrationProblem::Field::kCentreY:
      return "intrinsics";
    case CalibrationProblem::Field::kDistortion:
      return "distortion_coefficients";
    case CalibrationProblem::Field::kRate:
      return "rate_hz";
  }
  return "-";
}

std::string formatTransform(const Eigen::Isometry3d& T) {
  const Eigen::Matrix4d m = T.matrix();
  std::string rows;
  for (int r = 0; r < 4; ++r) {
    rows += r == 0 ? "  data: [" : "         ";
    for (int c = 0; c < 4; ++c) {
      rows += fmt::format("{}", m(r, c));
      if (r * 4 + c < 15) rows += ", ";
    }
    rows += r == 3 ? "]\n" : "\n";
  }
  return "T_BS:\n  cols: 4\n  rows: 4\n" + rows;
}

}  // namespace

Eigen::Isometry3d readRigidTransform(const YamlFile& yaml, const std::string& key) {
  const Eigen::Matrix4d m = yaml.getMatrix(key, 4, 4);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  // 1e-3 admits rotations printed with 6-7 significant digits, as config files have them.
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0.0)
    yaml.fail(key, "the rotation block is not a rotation matrix");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    yaml.fail(key, "the last row must be [0, 0, 0, 1]");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

CameraCalibration readCameraSensorYaml(const std::filesystem::path& path) {
  return readCameraSensorYaml(YamlFile(path));
}

CameraCalibration readCameraSensorYaml(const YamlFile& yaml) {
  CameraCalibration c;
  c.T_B_S = readRigidTransform(yaml, "T_BS");
  c.rate_hz = positive(yaml, "rate_hz");
  const auto resolution = yaml.getDoubles("resolution", 2);
  // Range first: casting a double beyond int's range (1e30) to int is undefined (it gave
  // -2147483648 here).
  if (!within(resolution[0], 1, kMaxImageSide) || !within(resolution[1], 1, kMaxImageSide) ||
      resolution[0] != std::floor(resolution[0]) || resolution[1] != std::floor(resolution[1]))
    yaml.fail("resolution", fmt::format("expected two integers [width, height] within [1, {}] px, found [{}, {}]",
                                        kMaxImageSide, resolution[0], resolution[1]));
  c.width = static_cast<int>(resolution[0]);
  c.height = static_cast<int>(resolution[1]);
  c.camera_model = yaml.getString("camera_model");
  if (c.camera_model != "pinhole")
    yaml.fail("camera_model", fmt::format("unknown camera model '{}' (supported: pinhole)", c.camera_model));
  const auto intrinsics = yaml.getDoubles("intrinsics", 4);
  for (int i = 0; i < 4; ++i) c.intrinsics[i] = intrinsics[static_cast<std::size_t>(i)];
  if (!(c.intrinsics[0] > 0 && c.intrinsics[1] > 0)) yaml.fail("intrinsics", "focal lengths must be positive");
  c.distortion_model = yaml.getString("distortion_model");
  if (c.distortion_model == "radtan") c.distortion_model = "radial-tangential";
  if (c.distortion_model != "radial-tangential" && c.distortion_model != "equidistant")
    yaml.fail("distortion_model", fmt::format("unknown distortion model '{}' (supported: radial-tangential, "
                                              "equidistant)",
                                              c.distortion_model));
  c.distortion = yaml.getDoubles("distortion_coefficients", 4);
  if (const auto problem = findCalibrationProblem(c, true)) yaml.fail(sensorYamlKey(problem->field), problem->what);
  return c;
}

ImuCalibration readImuSensorYaml(const std::filesystem::path& path) {
  return readImuSensorYaml(YamlFile(path));
}

ImuCalibration readImuSensorYaml(const YamlFile& yaml) {
  ImuCalibration c;
  c.T_B_S = readRigidTransform(yaml, "T_BS");
  c.rate_hz = yaml.getDouble("rate_hz");
  requireWithin(yaml.path(), "rate_hz", c.rate_hz, kMinImuRateHz, kMaxImuRateHz, "Hz");
  c.gyroscope_noise_density = noiseDensity(yaml, "gyroscope_noise_density", "rad/s/sqrt(Hz)");
  c.gyroscope_random_walk = noiseDensity(yaml, "gyroscope_random_walk", "rad/s^2/sqrt(Hz)");
  c.accelerometer_noise_density = noiseDensity(yaml, "accelerometer_noise_density", "m/s^2/sqrt(Hz)");
  c.accelerometer_random_walk = noiseDensity(yaml, "accelerometer_random_walk", "m/s^3/sqrt(Hz)");
  return c;
}

Eigen::Isometry3d readSensorExtrinsics(const std::filesystem::path& path) {
  const YamlFile yaml(path);
  return readRigidTransform(yaml, "T_BS");
}

void writeCameraSensorYaml(const std::filesystem::path& path, const CameraCalibration& c, const std::string& comment) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\n";
    out << fmt::format("comment: {}\n\n# Sensor extrinsics wrt. the body-frame.\n", comment);
    out << formatTransform(c.T_B_S);
    out << fmt::format("\n# Camera specific definitions.\nrate_hz: {}\nresolution: [{}, {}]\ncamera_model: {}\n",
                       c.rate_hz, c.width, c.height, c.camera_model);
    out << fmt::format("intrinsics: [{}, {}, {}, {}] #fu, fv, cu, cv\n", c.intrinsics[0], c.intrinsics[1],
                       c.intrinsics[2], c.intrinsics[3]);
    out << fmt::format("distortion_model: {}\ndistortion_coefficients: [{}]\n", c.distortion_model,
                       fmt::join(c.distortion, ", "));
  });
}

void writeImuSensorYaml(const std::filesystem::path& path, const ImuCalibration& c, const std::string& comment) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << fmt::format("%YAML:1.0\nsensor_type: imu\ncomment: {}\n\n# Sensor extrinsics wrt. the body-frame.\n",
                       comment);
    out << formatTransform(c.T_B_S);
    out << fmt::format("rate_hz: {}\n\n# inertial sensor noise model parameters (static)\n", c.rate_hz);
    out << fmt::format("gyroscope_noise_density: {}     # [ rad / s / sqrt(Hz) ]\n", c.gyroscope_noise_density);
    out << fmt::format("gyroscope_random_walk: {}       # [ rad / s^2 / sqrt(Hz) ]\n", c.gyroscope_random_walk);
    out << fmt::format("accelerometer_noise_density: {}  # [ m / s^2 / sqrt(Hz) ]\n", c.accelerometer_noise_density);
    out << fmt::format("accelerometer_random_walk: {}    # [ m / s^3 / sqrt(Hz) ]\n", c.accelerometer_random_walk);
  });
}

void writeExtrinsicsOnlyYaml(const std::filesystem::path& path, const Eigen::Isometry3d& T_B_S,
                             const std::string& sensor_type, const std::string& comment) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << fmt::format("%YAML:1.0\nsensor_type: {}\ncomment: {}\n\n", sensor_type, comment);
    out << formatTransform(T_B_S);
  });
}

}  // namespace supervins

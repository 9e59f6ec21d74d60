#pragma once
// The calibration files of the EuRoC/ASL format (mav0/<sensor>/sensor.yaml).

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins {

class YamlFile;

struct CameraCalibration {
  std::string camera_model = "pinhole";
  /// "radial-tangential" (k1 k2 p1 p2) or "equidistant" (k1 k2 k3 k4, Kannala-Brandt).
  std::string distortion_model = "radial-tangential";
  Eigen::Vector4d intrinsics = Eigen::Vector4d::Zero();  ///< fu fv cu cv [px]
  std::vector<double> distortion;
  int width = 0;
  int height = 0;
  double rate_hz = 0.0;
  Eigen::Isometry3d T_B_S = Eigen::Isometry3d::Identity();  ///< sensor to body (IMU) frame
};

/// IMU sample rates accepted [Hz]: below 1 Hz nothing can be integrated between two frames;
/// 10 kHz is beyond the fastest MEMS IMUs' output rates (ADIS/BMI families: up to ~6.4 kHz).
inline constexpr double kMinImuRateHz = 1.0;
inline constexpr double kMaxImuRateHz = 10000.0;

struct ImuCalibration {
  Eigen::Isometry3d T_B_S = Eigen::Isometry3d::Identity();
  double rate_hz = 0.0;
  double gyroscope_noise_density = 0.0;      ///< rad / s / sqrt(Hz)
  double gyroscope_random_walk = 0.0;        ///< rad / s^2 / sqrt(Hz)
  double accelerometer_noise_density = 0.0;  ///< m / s^2 / sqrt(Hz)
  double accelerometer_random_walk = 0.0;    ///< m / s^3 / sqrt(Hz)
};

/// Throws ConfigError naming the file and key for missing or invalid values, including values
/// beyond plausibility bounds (camera_calibration_check.h; IMU rate kMinImuRateHz ..
/// kMaxImuRateHz, noise densities and random walks in (0, 1] SI units).
CameraCalibration readCameraSensorYaml(const std::filesystem::path& path);
ImuCalibration readImuSensorYaml(const std::filesystem::path& path);
/// The same from a parsed file (a sensor.yaml held in memory, as a converted bag carries it).
CameraCalibration readCameraSensorYaml(const YamlFile& yaml);
ImuCalibration readImuSensorYaml(const YamlFile& yaml);
/// Reads T_BS alone (body.yaml, the ground-truth sensor.yaml).
Eigen::Isometry3d readSensorExtrinsics(const std::filesystem::path& path);

/// A 4x4 rigid transform under `key` ({rows, cols, data} or !!opencv-matrix): the rotation block
/// must be a rotation to the 6-7 digits files print (|R^T R - I| <= 1e-3), the last row
/// [0, 0, 0, 1]; the rotation is re-orthonormalised. Throws ConfigError naming the file and key.
Eigen::Isometry3d readRigidTransform(const YamlFile& yaml, const std::string& key);

void writeCameraSensorYaml(const std::filesystem::path& path, const CameraCalibration& calibration,
                           const std::string& comment);
void writeImuSensorYaml(const std::filesystem::path& path, const ImuCalibration& calibration,
                        const std::string& comment);
void writeExtrinsicsOnlyYaml(const std::filesystem::path& path, const Eigen::Isometry3d& T_B_S,
                             const std::string& sensor_type, const std::string& comment);

}  // namespace supervins

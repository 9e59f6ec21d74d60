#pragma once
// The plain values that flow from a dataset source into the front end and the estimator.

#include <filesystem>
#include <optional>
#include <variant>

#include <Eigen/Core>

#include "supervins/common/time.h"

namespace supervins {

struct ImuSample {
  TimestampNs t = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< angular rate in the IMU frame [rad/s]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< specific force in the IMU frame [m/s^2]
};

/// One camera instant: the left image and, in stereo, the right one taken at the same time.
/// Images are referenced by path and decoded only when the consumer asks for them.
struct CameraFrameRef {
  TimestampNs t = 0;
  std::size_t index = 0;  ///< position in cam0's list
  std::filesystem::path left;
  std::optional<std::filesystem::path> right;
};

using SensorEvent = std::variant<ImuSample, CameraFrameRef>;

}  // namespace supervins

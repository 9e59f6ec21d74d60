#pragma once
// Builds the camera model that a calibration names.

#include <memory>

#include "supervins/camera/camera_model.h"
#include "supervins/io/euroc_sensor_yaml.h"

namespace supervins::camera {

/// Throws ConfigError for an unsupported model or wrong coefficient count.
std::unique_ptr<CameraModel> makeCameraModel(const CameraCalibration& calibration);

}  // namespace supervins::camera

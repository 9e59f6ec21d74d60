#include "supervins/camera/camera_factory.h"

#include <fmt/format.h>

#include "supervins/camera/pinhole_equidistant.h"
#include "supervins/camera/pinhole_radtan.h"
#include "supervins/common/error.h"

namespace supervins::camera {

std::unique_ptr<CameraModel> makeCameraModel(const CameraCalibration& c) {
  if (c.camera_model != "pinhole")
    throw ConfigError("calibration", "camera_model", fmt::format("unsupported camera model '{}'", c.camera_model));
  if (c.distortion.size() != 4)
    throw ConfigError("calibration", "distortion_coefficients",
                      fmt::format("expected 4 coefficients, found {}", c.distortion.size()));
  const std::array<double, 4> d = {c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3]};
  if (c.distortion_model == "radial-tangential")
    return std::make_unique<PinholeRadtan>(c.width, c.height, c.intrinsics, d);
  if (c.distortion_model == "equidistant")
    return std::make_unique<PinholeEquidistant>(c.width, c.height, c.intrinsics, d);
  throw ConfigError("calibration", "distortion_model",
                    fmt::format("unsupported distortion model '{}'", c.distortion_model));
}

}  // namespace supervins::camera

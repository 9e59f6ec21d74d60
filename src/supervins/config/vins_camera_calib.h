#pragma once
// Camera calibration files in VINS-Fusion's format (camodocal's, named by a config's
// `cam0_calib` / `cam1_calib`):
//
//   model_type: PINHOLE                  model_type: KANNALA_BRANDT
//   image_width: 752                     image_width: 848
//   image_height: 480                    image_height: 800
//   distortion_parameters:               projection_parameters:
//     {k1, k2, p1, p2}                     {k2, k3, k4, k5, mu, mv, u0, v0}
//   projection_parameters:
//     {fx, fy, cx, cy}
//
// KANNALA_BRANDT's k2..k5 are the coefficients of theta^3..theta^9, the same polynomial as the
// EuRoC/Kalibr "equidistant" model's k1..k4. Other models (MEI, SCARAMUZZA) are rejected.

#include <filesystem>

#include "supervins/io/euroc_sensor_yaml.h"

namespace supervins {

/// Reads the intrinsics; T_B_S and rate_hz are left at their defaults (the main config holds
/// the extrinsics). Throws ConfigError naming the file and the key (e.g.
/// "projection_parameters.fx") for missing or invalid values and unknown models.
CameraCalibration readVinsCameraCalib(const std::filesystem::path& path);

}  // namespace supervins

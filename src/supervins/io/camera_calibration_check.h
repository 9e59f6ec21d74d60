#pragma once
// Plausibility of a camera calibration, whichever file it came from (EuRoC sensor.yaml, a
// VINS-Fusion calibration file, the simulator's config): resolution, focal lengths, principal
// point, distortion, and that the distortion can be inverted over the image. Each reader maps the
// offending field to its own key, so that the message names what the user has to edit.

#include <cstddef>
#include <optional>
#include <string>

#include "supervins/io/euroc_sensor_yaml.h"

namespace supervins {

/// Largest image side accepted [px]: 16384 is beyond every machine-vision and phone sensor in
/// use (a 268 MP frame), and keeps width * height and every pixel index inside an int.
inline constexpr int kMaxImageSide = 16384;

/// Camera frame rates accepted [Hz]: below 1 Hz there is no visual odometry to speak of (the
/// scene changes completely between frames); above 1 kHz is beyond global-shutter machine
/// vision cameras at VGA.
inline constexpr double kMinCameraRateHz = 1.0;
inline constexpr double kMaxCameraRateHz = 1000.0;

struct CalibrationProblem {
  enum class Field { kWidth, kHeight, kFocalX, kFocalY, kCentreX, kCentreY, kDistortion, kRate };
  Field field = Field::kWidth;
  /// For kDistortion: which coefficient (0-based), or the whole list when the problem is the
  /// model's shape (it folds over inside the image).
  std::optional<std::size_t> coefficient;
  std::string what;
};

/// The first implausible value of `c`, or nothing. `check_rate`: rate_hz must be a camera rate
/// (readers whose files carry no rate leave it 0 and pass false). Bounds and why:
///   width, height   1 .. kMaxImageSide px
///   fx, fy          max(width, height) / 100 .. 100 * max(width, height) px: a focal length of
///                   1/100 of the image puts its edge ~89 deg off-axis, 100x is a 0.6 deg
///                   telescope; anything outside is a unit or typing error
///   cx, cy          on the image (0 .. width, 0 .. height): lenses are centred on the sensor
///   radial-tangential k1, k2   |k| <= 10: |k1| <= 1 covers real wide-angle lenses; k1 = 10
///                   moves a point 27 deg off-axis (r = 0.5) outwards by 250 % of its radius
///                   p1, p2     |p| <= 0.1: decentring from misaligned lens elements, 1e-5 ..
///                   1e-2 in real calibrations; 0.1 shifts a point 45 deg off-axis by 10-30 %
///                   of the focal length
///   equidistant k1 .. k4       |k| <= 10 (Kannala-Brandt fits give |k| < 1)
///   and the model must be invertible over the image: the distorted radius must grow with the
///   ray's angle out to the farthest image corner (radial-tangential: a perspective lens covers
///   the whole sensor), or out to the nearest image edge (equidistant: a circular fisheye's
///   corners may lie outside its image circle, where the polynomial was never fitted).
std::optional<CalibrationProblem> findCalibrationProblem(const CameraCalibration& c, bool check_rate);

}  // namespace supervins

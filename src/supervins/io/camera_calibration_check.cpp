#include "supervins/io/camera_calibration_check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "supervins/common/bounds.h"

namespace supervins {

namespace {

using Field = CalibrationProblem::Field;

CalibrationProblem problem(Field field, std::string what, std::optional<std::size_t> coefficient = {}) {
  return CalibrationProblem{field, coefficient, std::move(what)};
}

// Where a distortion model stops mapping rays onto the image one to one.
struct Fold {
  double x = 0.0;        ///< the ray (undistorted radius or angle) where it happens
  bool reached = false;  ///< false: it grew all the way to x_max without reaching the target
};

// Walks `radius(x)` (the distorted normalised radius of a ray at x: the undistorted radius for
// radial-tangential, the angle for equidistant) from 0 to `x_max` in small steps. Returns the
// first x where it stops growing before it reaches `target` (the model folds over there: the
// pixels beyond it have two rays or none), x_max when it never reaches `target`, or nothing when
// it grows all the way to `target`.
std::optional<Fold> foldBefore(const std::function<double(double)>& radius, double target, double x_max) {
  // Steps of target / 2000 resolve the fold to 0.05 % of the image radius; the walk usually
  // ends after ~2000 steps (the model reaches the target), at most after x_max / step.
  const double step = std::max(target / 2000.0, 1e-6);
  double previous = 0.0;
  for (double x = step; x <= x_max; x += step) {
    const double r = radius(x);
    if (!(r > previous)) return Fold{x, true};
    if (r >= target) return std::nullopt;
    previous = r;
  }
  return Fold{x_max, false};
}

}  // namespace

std::optional<CalibrationProblem> findCalibrationProblem(const CameraCalibration& c, bool check_rate) {
  if (c.width < 1 || c.width > kMaxImageSide)
    return problem(Field::kWidth,
                   fmt::format("image width must be within [1, {}] px, found {}", kMaxImageSide, c.width));
  if (c.height < 1 || c.height > kMaxImageSide)
    return problem(Field::kHeight,
                   fmt::format("image height must be within [1, {}] px, found {}", kMaxImageSide, c.height));
  const double side = std::max(c.width, c.height);
  const double f_min = side / 100.0;
  const double f_max = side * 100.0;
  const auto focal = [&](double f, const char* name) {
    return fmt::format(
        "focal length {} must be within [{}, {}] px (1/100 to 100 times the longer image side), found {}", name, f_min,
        f_max, f);
  };
  if (!within(c.intrinsics[0], f_min, f_max)) return problem(Field::kFocalX, focal(c.intrinsics[0], "fx"));
  if (!within(c.intrinsics[1], f_min, f_max)) return problem(Field::kFocalY, focal(c.intrinsics[1], "fy"));
  if (!within(c.intrinsics[2], 0.0, c.width))
    return problem(Field::kCentreX, fmt::format("principal point cx must be on the image, within [0, {}] px, found {}",
                                                c.width, c.intrinsics[2]));
  if (!within(c.intrinsics[3], 0.0, c.height))
    return problem(Field::kCentreY, fmt::format("principal point cy must be on the image, within [0, {}] px, found {}",
                                                c.height, c.intrinsics[3]));
  if (check_rate && !within(c.rate_hz, kMinCameraRateHz, kMaxCameraRateHz))
    return problem(Field::kRate, fmt::format("camera rate must be within [{}, {}] Hz, found {}", kMinCameraRateHz,
                                             kMaxCameraRateHz, c.rate_hz));

  const bool radtan = c.distortion_model == "radial-tangential";
  const bool equidistant = c.distortion_model == "equidistant";
  if (!radtan && !equidistant) return std::nullopt;  // the readers reject unknown models themselves
  if (c.distortion.size() != 4)
    return problem(Field::kDistortion,
                   fmt::format("expected 4 distortion coefficients, found {}", c.distortion.size()));
  for (std::size_t i = 0; i < 4; ++i) {
    const double bound = radtan && i >= 2 ? 0.1 : 10.0;
    const std::string name = radtan ? std::array<const char*, 4>{"k1", "k2", "p1", "p2"}[i] : fmt::format("k{}", i + 1);
    if (!within(c.distortion[i], -bound, bound))
      return problem(Field::kDistortion,
                     fmt::format("distortion coefficient {} must be within [-{}, {}], found {} (no real lens is "
                                 "distorted that much; is it in the right unit and the right model?)",
                                 name, bound, bound, c.distortion[i]),
                     i);
  }

  // How far out the model has to map, on the normalised plane: to the farthest image corner
  // (radial-tangential), to the nearest image edge (equidistant; see the header).
  const double fx = c.intrinsics[0];
  const double fy = c.intrinsics[1];
  const double cx = c.intrinsics[2];
  const double cy = c.intrinsics[3];
  const double left = cx / fx;
  const double right = (c.width - cx) / fx;
  const double top = cy / fy;
  const double bottom = (c.height - cy) / fy;
  const double target =
      radtan ? std::hypot(std::max(left, right), std::max(top, bottom)) : std::min({left, right, top, bottom});
  if (!(target > 0.0)) return std::nullopt;
  const std::vector<double>& k = c.distortion;
  if (radtan) {
    // The radial part r (1 + k1 r^2 + k2 r^4) over the undistorted radius r = tan(angle); the
    // tangential terms are bounded above and move points by far less. A pinhole ray at r = 100
    // is 89.4 deg off-axis: the corners must be reached before that.
    const auto radius = [&](double r) { return r * (1.0 + r * r * (k[0] + r * r * k[1])); };
    const std::optional<Fold> fold = foldBefore(radius, target, 100.0);
    if (fold && fold->reached)
      return problem(Field::kDistortion,
                     fmt::format("the radial distortion (k1 {}, k2 {}) stops growing at distorted radius {:.3g} "
                                 "({:.1f} deg off-axis), before the image corner (distorted radius {:.3g}): the "
                                 "model cannot be inverted over the image",
                                 k[0], k[1], radius(fold->x), std::atan(fold->x) * 180.0 / std::numbers::pi, target));
    if (fold)
      return problem(Field::kFocalX,
                     fmt::format("the image corner (distorted radius {:.3g} of the focal length) lies more than "
                                 "89.4 deg off-axis, beyond what a pinhole camera sees: focal length too short",
                                 target));
  } else {
    // Kannala-Brandt: theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8) over the
    // ray's angle theta, up to 180 deg.
    const auto radius = [&](double t) {
      const double t2 = t * t;
      return t * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
    };
    const std::optional<Fold> fold = foldBefore(radius, target, std::numbers::pi);
    if (fold && fold->reached)
      return problem(Field::kDistortion,
                     fmt::format("the equidistant distortion (k1 {}, k2 {}, k3 {}, k4 {}) stops growing at {:.1f} deg "
                                 "off-axis (distorted radius {:.3g}), before the nearest image edge (distorted radius "
                                 "{:.3g}): the model cannot be inverted over the image",
                                 k[0], k[1], k[2], k[3], fold->x * 180.0 / std::numbers::pi, radius(fold->x), target));
    if (fold)
      return problem(Field::kFocalX,
                     fmt::format("the nearest image edge (distorted radius {:.3g}) lies more than 180 deg off-axis: "
                                 "focal length too short for this distortion",
                                 target));
  }
  return std::nullopt;
}

}  // namespace supervins

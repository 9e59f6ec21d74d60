#pragma once
// What a front end hands to the estimator for one camera instant: every tracked feature with
// its id, seen in the left and/or right image. This is the arrow Frontend -> Estimator in the
// data flow; it is a plain value so that either side can be driven from a test, and it lives in
// its own module (`types`) that both sides depend on, so that neither depends on the other.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "supervins/common/time.h"

namespace supervins {

using FeatureId = std::uint64_t;

struct FeatureObservation {
  FeatureId id = 0;
  int camera = 0;  ///< 0 = cam0 (left), 1 = cam1 (right)
  /// Measured pixel, in the distorted image.
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  /// The same point on the undistorted normalised plane (x/z, y/z) of its camera.
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  /// Velocity on the normalised plane [1/s], for online time-offset estimation (VINS-Fusion's
  /// td model); zero for a newly detected feature.
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
};

struct FeatureFrame {
  TimestampNs t = 0;
  /// Sorted by (id, camera); a stereo feature appears twice, once per camera.
  std::vector<FeatureObservation> observations;
};

}  // namespace supervins

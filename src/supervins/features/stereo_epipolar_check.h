#pragma once
// Rejects left-right matches that violate the calibrated stereo geometry. With known
// extrinsics the epipolar line of a left point in the right image is fixed, so a wrong KLT
// match (repeated texture, occlusion) shows up as a distance from that line, which no
// estimated model can absorb. KLT's left-right-left check alone misses matches that are wrong
// consistently in both directions.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins::features {

class StereoEpipolarCheck {
 public:
  /// `T_left_right` maps right-camera points into the left camera frame. `threshold_px` is the
  /// largest distance to the epipolar line, in pixels of a virtual camera with focal length
  /// `virtual_focal_px` (the same convention as F_threshold).
  StereoEpipolarCheck(const Eigen::Isometry3d& T_left_right, double threshold_px, double virtual_focal_px);

  /// Distance [virtual px] of a match to the epipolar geometry: the larger of the two
  /// point-to-epipolar-line distances, so that the test is symmetric in the two images.
  double error(const Eigen::Vector2d& xy_left, const Eigen::Vector2d& xy_right) const;
  bool accepts(const Eigen::Vector2d& xy_left, const Eigen::Vector2d& xy_right) const {
    return error(xy_left, xy_right) <= threshold_px_;
  }

 private:
  Eigen::Matrix3d essential_;  // x_left^T E x_right = 0
  double threshold_px_;
  double virtual_focal_px_;
};

}  // namespace supervins::features

#pragma once
// The frame-pair ruler's geometry: how well one pair of images' correspondences agree with the
// ground-truth relative pose. The relative pose from the correspondences alone (essential matrix
// with RANSAC, recoverPose, then Levenberg-Marquardt on the inliers' Sampson error) against the
// ground truth gives the rotation and the translation direction errors; the ground-truth epipolar geometry gives each
// correspondence's distance to its epipolar lines, and so the precision.

#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/common/pose.h"

namespace supervins::eval {

/// T_world_body at `t`: positions interpolated linearly and orientations by slerp between the
/// two poses around `t` (sorted trajectory); nullopt when `t` lies outside it.
std::optional<Eigen::Isometry3d> interpolatePose(const Trajectory& trajectory, TimestampNs t);

struct TwoViewOptions {
  double ransac_threshold_px = 1.0;  ///< findEssentialMat's threshold
  double ransac_confidence = 0.999;
  double correct_px = 1.0;  ///< a correspondence is correct within this of both its epipolar lines
  /// Pairs with a shorter ground-truth baseline get no translation-direction error (NaN): there
  /// the direction is not observable.
  double min_baseline_m = 0.02;
};

struct TwoViewScore {
  int correspondences = 0;
  int ransac_inliers = 0;
  int correct = 0;  ///< within correct_px of the ground-truth epipolar lines
  double precision = std::numeric_limits<double>::quiet_NaN();  ///< correct / correspondences
  /// false: fewer than 5 correspondences or no essential matrix; the errors are then 180 deg
  /// (the translation's only where it is observable), so that a failure counts as the worst
  /// result in a median.
  bool pose_found = false;
  double rotation_error_deg = 180.0;
  double translation_error_deg = std::numeric_limits<double>::quiet_NaN();  ///< NaN below min_baseline_m
  double baseline_m = 0.0;         ///< ground-truth distance between the camera centres
  double true_rotation_deg = 0.0;  ///< ground-truth rotation angle between the two views
};

/// Distance [normalised-plane units] of a correspondence (x0 in view A, x1 in view B, on the
/// undistorted normalised planes) to its epipolar lines under the essential matrix E
/// (x1^T E x0 = 0): the larger of x1's distance to E x0 and x0's distance to E^T x1.
double symmetricEpipolarDistance(const Eigen::Matrix3d& E, const Eigen::Vector2d& x0, const Eigen::Vector2d& x1);

/// Scores the correspondences x0[k] <-> x1[k] (undistorted normalised-plane points of views A
/// and B) against the ground truth T_B_A (maps points of camera A's frame into camera B's).
/// `focal_px` turns the pixel thresholds into normalised units.
TwoViewScore scoreTwoView(const std::vector<Eigen::Vector2d>& x0, const std::vector<Eigen::Vector2d>& x1,
                          const Eigen::Isometry3d& T_B_A, double focal_px, const TwoViewOptions& options = {});

}  // namespace supervins::eval

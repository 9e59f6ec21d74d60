#pragma once
// The front end's interface: images in, tracked features with ids out. The classical tracker
// (KltFeatureTracker) and the learned one (SuperPoint + LightGlue, issue 7) both implement it,
// so the pipeline and the tests drive either the same way.

#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "supervins/camera/camera_model.h"
#include "supervins/types/feature_frame.h"
#include "supervins/types/frame_features.h"
#include "supervins/frontend/stereo_images.h"

namespace supervins {

/// The cameras a tracker lifts its pixels through.
struct TrackerCameras {
  std::shared_ptr<const camera::CameraModel> cam0;
  /// Null for a monocular tracker.
  std::shared_ptr<const camera::CameraModel> cam1;
  /// Maps cam1 points into cam0 (T_cam0_cam1 = T_body_cam0^-1 * T_body_cam1); used in stereo.
  Eigen::Isometry3d T_cam0_cam1 = Eigen::Isometry3d::Identity();

  bool isStereo() const { return cam1 != nullptr; }
};

/// What happened in the last track() call; for progress lines and for tests.
struct TrackingStats {
  int tracked = 0;          ///< features carried over from the previous frame
  int rejected_ransac = 0;  ///< of those, dropped by the two-view RANSAC
  int rejected_anchor = 0;  ///< of those, dropped because their patch no longer matched its anchor
  int refined_anchor = 0;   ///< of those, moved by the anchor-patch refinement
  int dropped_by_mask = 0;  ///< dropped because a longer track was within min_dist
  int detected = 0;         ///< new features
  int stereo_matched = 0;   ///< features also found in the right image
  int stereo_rejected = 0;  ///< right-image matches dropped by the epipolar test
};

class FeatureTracker {
 public:
  virtual ~FeatureTracker() = default;

  /// A short name for logs and the command line ("klt", "superpoint").
  virtual std::string name() const = 0;

  /// Tracks the features of the previous call into `images`, drops outliers, detects new
  /// features where there is room and, in stereo, finds them in the right image. A new feature
  /// gets a fresh id; a tracked one keeps its id. Throws InputError for an image of the wrong
  /// size or type, or a time stamp that is not after the previous one.
  virtual FeatureFrame track(const StereoImages& images) = 0;

  virtual const TrackingStats& lastStats() const = 0;

  /// Asks the tracker to keep, from the next track() call on, what its network computes on each
  /// cam0 image (frameFeatures()), so that loop closure need not run a network again: up to
  /// `max_keypoints` keypoints (its own, then the next strongest of the same pass; 0: its own).
  /// Returns false when the tracker has no network (KLT): frameFeatures() then stays null.
  virtual bool keepFrameFeatures(int /*max_keypoints*/) { return false; }
  /// What the network computed on the last track() call's cam0 image, or null (not kept, or the
  /// network did not run on that frame). Valid until the next track() call.
  virtual const FrameFeatures* frameFeatures() const { return nullptr; }
};

}  // namespace supervins

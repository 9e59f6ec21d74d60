#pragma once
// A keyframe as loop closure sees it. `LoopKeyframeInput` is the arrow Estimator -> Loop: the
// VIO pose and what the front end saw, with the 3D points the estimator knows (world frame).
// `LoopKeyframe` is what the database keeps: the same features with the points moved into the
// keyframe's own body frame, so that they stay valid whatever the pose graph later does to
// the keyframe's pose.

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/common/time.h"
#include "supervins/loop/compact_descriptors.h"
#include "supervins/loop/descriptor_kind.h"
#include "supervins/loop/keyframe_database.h"

namespace supervins::loop {

struct LoopKeyframeInput {
  TimestampNs t = 0;
  /// VIO estimate of the body (IMU) pose.
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  /// Pose of the camera the features come from (cam0) in the body frame.
  Eigen::Isometry3d T_body_cam = Eigen::Isometry3d::Identity();
  /// Size of the image the pixels refer to (LightGlue normalises keypoints with it).
  Eigen::Vector2i image_size = Eigen::Vector2i::Zero();
  /// Per feature: distorted pixel, undistorted normalised-plane point (x/z, y/z), descriptor
  /// (one row each), and its 3D point in the world frame (NaN where the estimator has none).
  std::vector<Eigen::Vector2f> pixels;
  std::vector<Eigen::Vector2d> normalized;
  DescriptorMatrix descriptors;
  std::vector<Eigen::Vector3d> points_world;
};

struct LoopKeyframe {
  KeyframeIndex index = 0;
  /// 0 for keyframes loaded from a map, 1 for this run's.
  int session = 1;
  TimestampNs t = 0;
  Eigen::Isometry3d T_body_cam = Eigen::Isometry3d::Identity();
  Eigen::Vector2i image_size = Eigen::Vector2i::Zero();
  std::vector<Eigen::Vector2f> pixels;
  std::vector<Eigen::Vector2d> normalized;
  /// One per feature, int8 unless the run asked for float (compact_descriptors.h).
  CompactDescriptors descriptors;
  /// In this keyframe's body frame; NaN where unknown.
  std::vector<Eigen::Vector3f> points_body;

  std::size_t size() const { return normalized.size(); }
  bool hasPoint(std::size_t i) const { return std::isfinite(points_body[i].x()); }
  std::size_t pointCount() const;
  std::size_t memoryBytes() const;
};

/// Checks sizes and values (InputError with what is wrong) and moves the points into the body
/// frame. `dimension` is the descriptor length in use; `storage` how the descriptors are kept.
LoopKeyframe makeLoopKeyframe(const LoopKeyframeInput& input, int dimension,
                              DescriptorStorage storage = DescriptorStorage::kInt8);

}  // namespace supervins::loop

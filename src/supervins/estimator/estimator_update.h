#pragma once
// What the estimator reports after each feature frame: the newest state, what happened
// (initialising, tracking, recovering from a failure, and why), how long the stages took, and
// the keyframes of the window with their landmarks (the arrow Estimator -> Loop closure).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "supervins/common/pose.h"
#include "supervins/common/time.h"
#include "supervins/types/feature_frame.h"

namespace supervins {

enum class EstimatorStatus {
  /// No state yet: collecting frames until the window can be initialised. `has_pose` is false.
  kInitialising,
  /// Normal operation: the pose is the optimised window's newest state.
  kTracking,
  /// A failure was detected and the estimator is re-initialising. The pose is the last good
  /// state propagated with the IMU, so the output trajectory continues; once re-initialised,
  /// the new solution is re-anchored to it (`event` says so) and the status is kTracking again.
  kReinitialising,
};

const char* toString(EstimatorStatus status);

/// A landmark of the window as seen from one keyframe.
struct WindowLandmarkObservation {
  FeatureId id = 0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  /// Its measurement in this keyframe's cam0: undistorted normalised plane and distorted pixel.
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

struct WindowKeyframe {
  /// Camera time stamp of the frame (as given in FeatureFrame::t).
  TimestampNs t = 0;
  StampedPose T_world_body;
  /// Triangulated landmarks observed in this frame's cam0.
  std::vector<WindowLandmarkObservation> landmarks;
};

struct EstimatorTimings {
  double preintegration_ms = 0.0;  ///< IMU integration up to this frame
  double initialisation_ms = 0.0;  ///< SfM / alignment tries (0 once tracking)
  double optimisation_ms = 0.0;    ///< building and solving the window problem
  double marginalisation_ms = 0.0; ///< building the prior and sliding the window
  double total_ms = 0.0;           ///< the whole addFeatureFrame call
};

/// Sensor faults the estimator met since it was constructed (running totals).
struct EstimatorFaultCounts {
  int imu_non_finite = 0;     ///< IMU samples dropped: NaN or inf reading
  int imu_out_of_range = 0;   ///< IMU samples dropped: beyond acc_max / gyr_max
  int imu_out_of_order = 0;   ///< IMU samples dropped: time stamp not after the previous one
  int imu_gaps_bridged = 0;   ///< IMU gaps crossed while tracking (no IMU factor across them)
  int imu_gap_restarts = 0;   ///< IMU gaps that restarted the estimator (too long, or while initialising)
  double longest_imu_gap_s = 0.0;
  int frames_without_imu = 0;  ///< frames before the first IMU sample (not used)
};

struct EstimatorUpdate {
  /// Camera time stamp of the frame this update is for.
  TimestampNs t = 0;
  EstimatorStatus status = EstimatorStatus::kInitialising;
  /// Human-readable account of anything that happened on this frame ("initialised
  /// (monocular SfM + IMU alignment, scale 1.73)", "failure: accelerometer bias 3.1 m/s^2 >
  /// 2.5; re-initialising", "re-initialised after 1.4 s, anchored to the last good pose");
  /// empty when nothing noteworthy happened.
  std::string event;

  /// False while initialising (before the first successful initialisation).
  bool has_pose = false;
  /// T_world_body of the IMU (body) frame at time t; world is gravity aligned, z up.
  StampedPose T_world_body;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< in world [m/s]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  /// Current estimates of the online-calibrated quantities.
  Eigen::Isometry3d T_body_cam0 = Eigen::Isometry3d::Identity();
  double td = 0.0;

  /// Whether the frame was kept as a keyframe (parallax test) or will be dropped from the window.
  bool is_keyframe = false;
  /// Features of this frame with a triangulated landmark / all features of this frame.
  int num_tracked_landmarks = 0;
  int num_features = 0;
  int solver_iterations = 0;
  EstimatorTimings timings;
  EstimatorFaultCounts faults;

  /// The window's keyframes, oldest first (filled when EstimatorConfig::report_window).
  std::vector<WindowKeyframe> window;
  /// Time of every frame the window holds after this update (up to the newest, which may still
  /// go), oldest first, in every stage: while initialising `window` is empty, but any of these
  /// frames may become a keyframe, so a consumer keeping their images or features (loop
  /// closure) keeps these. Empty after a failure or without report_window.
  std::vector<TimestampNs> window_times;
};

}  // namespace supervins

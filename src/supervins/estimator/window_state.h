#pragma once
// The sliding window's state (OpenVINS' State, Basalt's frame states): per slot the frame's
// time, its pose T_world_body, velocity and IMU biases, and the IMU pre-integration that led to
// it; the camera extrinsics and the camera-IMU time offset shared by all slots. Plain values:
// the Ceres parameter blocks of an optimisation are the problem builder's (window_problem.h),
// packed from this state and unpacked into it.
//
// Slots 0 .. count-1 are in use; 0 is the oldest frame, count-1 the newest.

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/common/time.h"
#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/imu/imu_preintegration.h"

namespace supervins {

/// A rigid transform T_a_b as position and unit quaternion: x_a = q * x_b + p.
struct RigidPose {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

/// One window slot: a body state with its biases.
struct FrameState {
  TimestampNs t = 0;
  RigidPose T_world_body;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< in the world frame [m/s]
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
};

/// Propagates a state over one pre-integrated interval, correcting the deltas to the state's
/// biases (the time stamp is left to the caller).
void propagate(FrameState& s, const ImuPreintegration& pre, const Eigen::Vector3d& gravity);

class WindowState {
 public:
  /// `capacity` slots (window_size + 1: the window and the incoming frame).
  explicit WindowState(int capacity);

  int capacity() const { return static_cast<int>(frames_.size()); }
  int count() const { return count_; }
  bool full() const { return count_ == capacity(); }
  /// Takes slot count() into use (its contents are the caller's to set) and returns its index.
  int append();

  FrameState& frame(int k) { return frames_[k]; }
  const FrameState& frame(int k) const { return frames_[k]; }
  /// The interval from the frame in slot k - 1 to slot k (that of slot 0 led to the oldest frame
  /// and is not used by the window).
  ImuPreintegration& preintegration(int k) { return *preintegration_[k]; }
  const ImuPreintegration& preintegration(int k) const { return *preintegration_[k]; }
  /// Whether slot k's interval integrates real samples: false when it crosses an IMU gap
  /// (bridged: no IMU factor between slots k - 1 and k).
  bool imuOk(int k) const { return imu_ok_[k] != 0; }
  void setImuOk(int k, bool ok) { imu_ok_[k] = ok ? 1 : 0; }
  /// An interval that an IMU factor may use: real samples and at most 10 s long.
  bool imuFactorUsable(int k) const { return imuOk(k) && preintegration(k).sumDt() <= 10.0; }

  /// Camera c's pose in the body frame, shared by all slots.
  RigidPose& bodyCamera(int c) { return T_body_cam_[c]; }
  const RigidPose& bodyCamera(int c) const { return T_body_cam_[c]; }
  /// The camera-IMU time offset [s]: t_imu = t_cam + td.
  double& td() { return td_; }
  double td() const { return td_; }

  /// No slots in use (the calibration stays).
  void clear();
  /// Extrinsics and td back to the configured ones.
  void resetCalibration(const EstimatorConfig& config);

  /// The oldest frame leaves: every slot moves down by one (its pre-integration with it).
  void slideOldest();
  /// The second newest frame leaves: the newest takes its slot, and its interval is appended
  /// to the leaving frame's, so that the interval still runs from the frame before.
  void slideSecondNewest();

  /// Re-integrates every interval whose start frame's biases moved beyond the thresholds from
  /// those it was integrated with.
  void repropagateWhereBiasMoved(double accel_threshold, double gyro_threshold);

  /// Where the frames and cameras are now, for the feature tracks: a view of copies of the
  /// poses, valid until the next call.
  WindowGeometry geometry() const;

 private:
  int count_ = 0;
  std::vector<FrameState> frames_;
  std::vector<std::unique_ptr<ImuPreintegration>> preintegration_;
  std::vector<char> imu_ok_;
  std::array<RigidPose, 2> T_body_cam_;
  double td_ = 0.0;
  // The poses as WindowGeometry reads them (contiguous positions and orientations).
  mutable std::vector<Eigen::Vector3d> geometry_p_;
  mutable std::vector<Eigen::Quaterniond> geometry_q_;
};

}  // namespace supervins

#pragma once
// Visual-inertial alignment for monocular initialisation (VINS-Mono, Qin et al. 2018, sec. V-B):
// given up-to-scale camera poses from SfM over the window and the IMU pre-integrations between
// consecutive frames, estimate the gyroscope bias, then every frame's velocity, the gravity
// vector in the SfM frame and the metric scale by linear least squares, and finally refine
// gravity on its 2-DoF tangent space with its norm fixed.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/imu/imu_preintegration.h"

namespace supervins {

struct AlignmentFrame {
  /// Body orientation in the SfM (first-camera) frame: R_c0_ck * R_body_cam^T.
  Eigen::Matrix3d R_c0_body = Eigen::Matrix3d::Identity();
  /// Camera position in the SfM frame, up to the unknown scale.
  Eigen::Vector3d p_c0_cam = Eigen::Vector3d::Zero();
  /// Pre-integration from the previous frame to this one (unused for the first frame).
  ImuPreintegration* preintegration = nullptr;
};

/// Least-squares gyroscope bias change from the relative rotations of consecutive frames;
/// re-propagates every pre-integration at (accel bias 0 ... unchanged, gyro bias + change).
/// Returns the new gyro bias.
Eigen::Vector3d solveGyroscopeBias(std::vector<AlignmentFrame>& frames, const Eigen::Vector3d& gyro_bias);

struct AlignmentResult {
  bool ok = false;
  std::string failure;  ///< why not, when !ok
  double scale = 0.0;
  /// Gravity vector in the SfM frame (pointing down, norm g_norm).
  Eigen::Vector3d gravity_c0 = Eigen::Vector3d::Zero();
  /// Velocity of each frame in its own body frame.
  std::vector<Eigen::Vector3d> velocity_body;
};

struct AlignmentOptions {
  double g_norm = 9.81;
  double max_gravity_norm_error = 0.5;
  double max_scale = 1000.0;
};

/// Velocities, gravity and scale from the frames (after solveGyroscopeBias). `t_body_cam` is
/// cam0's position in the body frame.
AlignmentResult alignVisualInertial(const std::vector<AlignmentFrame>& frames, const Eigen::Vector3d& t_body_cam,
                                    const AlignmentOptions& options);

/// The rotation that takes `gravity` (any frame) to (0, 0, -|g|) with no rotation about z
/// applied beyond that (the yaw is fixed separately).
Eigen::Matrix3d rotationGravityToWorld(const Eigen::Vector3d& gravity);

/// Heading of a rotation: the yaw of its ZYX decomposition.
double yawOf(const Eigen::Matrix3d& R);

/// The rotation by `yaw` [rad] about the world z axis.
inline Eigen::Matrix3d yawRotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace supervins

#pragma once
// The four degrees of freedom a visual-inertial odometry drifts in: position and yaw. Roll and
// pitch are observable from gravity, so loop closure never touches them.
//
// Euler convention (as VINS-Fusion): R = Rz(yaw) * Ry(pitch) * Rx(roll), world z up.

#include <cmath>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins::loop {

/// Wraps an angle into [-pi, pi). Templated for Ceres jets (floor has a zero derivative, so
/// the wrap does not disturb the derivative).
template <typename T>
T normalizeAngle(const T& angle) {
  using std::floor;
  const T pi = T(std::numbers::pi);
  return angle - T(2.0) * pi * floor((angle + pi) / (T(2.0) * pi));
}

struct YawPitchRoll {
  double yaw = 0.0;
  double pitch = 0.0;
  double roll = 0.0;
};

inline YawPitchRoll yawPitchRoll(const Eigen::Matrix3d& R) {
  YawPitchRoll ypr;
  ypr.yaw = std::atan2(R(1, 0), R(0, 0));
  ypr.pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  ypr.roll = std::atan2(R(2, 1), R(2, 2));
  return ypr;
}

template <typename T>
Eigen::Matrix<T, 3, 3> rotationFromYawPitchRoll(const T& yaw, const T& pitch, const T& roll) {
  using std::cos;
  using std::sin;
  const T cy = cos(yaw), sy = sin(yaw), cp = cos(pitch), sp = sin(pitch), cr = cos(roll), sr = sin(roll);
  Eigen::Matrix<T, 3, 3> R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

inline Eigen::Matrix3d yawRotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

/// A rotation about world z and a translation: how loop closure moves a drifted pose,
/// T' = Rz(yaw) * T + t.
struct FourDofTransform {
  double yaw = 0.0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Isometry3d apply(const Eigen::Isometry3d& T) const {
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    const Eigen::Matrix3d Rz = yawRotation(yaw);
    out.linear() = Rz * T.linear();
    out.translation() = Rz * T.translation() + translation;
    return out;
  }
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear() = yawRotation(yaw);
    out.translation() = translation;
    return out;
  }
  /// The transform that takes `from` to `to` in yaw and position (their roll and pitch are
  /// assumed equal, as for a pose and its loop-corrected version).
  static FourDofTransform between(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
    FourDofTransform d;
    d.yaw = normalizeAngle(yawPitchRoll(to.linear()).yaw - yawPitchRoll(from.linear()).yaw);
    d.translation = to.translation() - yawRotation(d.yaw) * from.translation();
    return d;
  }
};

}  // namespace supervins::loop

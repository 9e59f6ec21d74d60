#pragma once
// The simulated body's motion: a quintic position spline and a cumulative SO(3) spline fitted
// to a source trajectory, played back from a start time at a speed factor. Simulation time t
// (seconds from the sequence start) maps to source time tau = start + speed * t, so a speed of
// 2 flies the same path twice as fast (velocity x2, acceleration x4, angular rate x2).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/common/pose.h"
#include "supervins/sim/position_spline.h"
#include "supervins/sim/so3_spline.h"

namespace supervins::sim {

/// Everything the IMU and the ground truth need at one instant, exact from the splines.
struct BodyState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< p_world_body [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();               ///< world frame [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();           ///< world frame, without gravity [m/s^2]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< R_world_body
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       ///< body frame [rad/s]
};

class BodyMotion {
 public:
  /// `start` is the source time (spline time, s) of simulation time 0.
  BodyMotion(PositionSpline position, So3Spline orientation, double start, double speed);

  /// Fits the splines to the part of `source` that simulation times [0, duration_s] use
  /// (source times start_offset_s .. start_offset_s + speed * duration_s after its first pose,
  /// plus a few knots either side). Throws std::invalid_argument when the source does not
  /// cover that span.
  static BodyMotion fitTrajectory(const Trajectory& source, double start_offset_s, double duration_s, double speed,
                                  double knot_spacing_s);

  BodyState state(double t) const;
  Eigen::Isometry3d pose(double t) const;  ///< T_world_body
  double speed() const { return speed_; }
  /// Derivatives of the source splines at simulation time t, scaled by the speed factor; used
  /// to bound integration errors in tests.
  Eigen::Vector3d positionDerivative(double t, int order) const;
  Eigen::Vector3d angularAcceleration(double t) const;

 private:
  double sourceTime(double t) const { return start_ + speed_ * t; }

  PositionSpline position_;
  So3Spline orientation_;
  double start_;
  double speed_;
};

}  // namespace supervins::sim

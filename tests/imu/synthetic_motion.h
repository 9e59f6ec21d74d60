#pragma once
// An analytic, smooth 6-DoF trajectory for tests: position and ZYX Euler angles are sums of
// sinusoids, so velocity, acceleration and body angular rate have closed forms. IMU readings
// are derived from those derivatives (no numerical differentiation), which makes them an
// independent ground truth for the integrators and estimators under test.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/io/sensor_data.h"

namespace supervins::test {

struct SyntheticMotion {
  // p_i(t) = offset_i + amp_i * sin(freq_i * t + phase_i)
  Eigen::Vector3d pos_offset{0.0, 0.0, 1.0};
  Eigen::Vector3d pos_amp{2.0, 1.5, 0.4};
  Eigen::Vector3d pos_freq{0.6, 0.8, 1.1};
  Eigen::Vector3d pos_phase{0.0, 1.0, 0.5};
  // roll, pitch, yaw(t) = offset + amp * sin(freq * t + phase)
  Eigen::Vector3d rpy_offset{0.0, 0.0, 0.0};
  Eigen::Vector3d rpy_amp{0.25, 0.2, 0.8};
  Eigen::Vector3d rpy_freq{0.9, 1.3, 0.5};
  Eigen::Vector3d rpy_phase{0.3, 0.0, 0.2};
  double g = 9.81;

  Eigen::Vector3d position(double t) const {
    return pos_offset + (pos_amp.array() * (pos_freq.array() * t + pos_phase.array()).sin()).matrix();
  }
  Eigen::Vector3d velocity(double t) const {
    return (pos_amp.array() * pos_freq.array() * (pos_freq.array() * t + pos_phase.array()).cos()).matrix();
  }
  Eigen::Vector3d acceleration(double t) const {
    return (-pos_amp.array() * pos_freq.array().square() * (pos_freq.array() * t + pos_phase.array()).sin())
        .matrix();
  }
  Eigen::Vector3d rpy(double t) const {
    return rpy_offset + (rpy_amp.array() * (rpy_freq.array() * t + rpy_phase.array()).sin()).matrix();
  }
  Eigen::Vector3d rpyRate(double t) const {
    return (rpy_amp.array() * rpy_freq.array() * (rpy_freq.array() * t + rpy_phase.array()).cos()).matrix();
  }
  /// R_world_body = Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Quaterniond orientation(double t) const {
    const Eigen::Vector3d e = rpy(t);
    return Eigen::Quaterniond(Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()));
  }
  /// Body angular rate for ZYX Euler angles: omega_b = [dr - dy sp; dp cr + dy sr cp; -dp sr + dy cr cp].
  Eigen::Vector3d gyro(double t) const {
    const Eigen::Vector3d e = rpy(t);
    const Eigen::Vector3d d = rpyRate(t);
    const double sr = std::sin(e.x()), cr = std::cos(e.x());
    const double sp = std::sin(e.y()), cp = std::cos(e.y());
    return {d.x() - d.z() * sp, d.y() * cr + d.z() * sr * cp, -d.y() * sr + d.z() * cr * cp};
  }
  /// Specific force in the body frame: R^T (a - gravity), gravity = (0, 0, -g).
  Eigen::Vector3d accel(double t) const {
    return orientation(t).conjugate() * (acceleration(t) + Eigen::Vector3d(0.0, 0.0, g));
  }
  ImuSample imu(TimestampNs t_ns) const {
    const double t = toSeconds(t_ns);
    return ImuSample{t_ns, gyro(t), accel(t)};
  }
};

}  // namespace supervins::test

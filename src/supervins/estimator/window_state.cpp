#include "supervins/estimator/window_state.h"

#include <algorithm>

namespace supervins {

void propagate(FrameState& s, const ImuPreintegration& pre, const Eigen::Vector3d& gravity) {
  const ImuPreintegration::Delta d = pre.corrected(s.accel_bias, s.gyro_bias);
  const double T = pre.sumDt();
  RigidPose& pose = s.T_world_body;
  pose.p = pose.p + s.velocity * T + 0.5 * gravity * T * T + pose.q * d.p;
  s.velocity = s.velocity + gravity * T + pose.q * d.v;
  pose.q = (pose.q * d.q).normalized();
}

WindowState::WindowState(int capacity) : frames_(capacity), imu_ok_(capacity, 1) {
  for (int k = 0; k < capacity; ++k) preintegration_.push_back(std::make_unique<ImuPreintegration>());
}

int WindowState::append() { return count_++; }

void WindowState::clear() {
  count_ = 0;
  std::fill(imu_ok_.begin(), imu_ok_.end(), 1);
}

void WindowState::resetCalibration(const EstimatorConfig& config) {
  for (int c = 0; c < 2; ++c) {
    T_body_cam_[c].p = config.T_body_cam[c].translation();
    T_body_cam_[c].q = Eigen::Quaterniond(config.T_body_cam[c].linear()).normalized();
  }
  td_ = config.td;
}

void WindowState::slideOldest() {
  for (int k = 0; k + 1 < count_; ++k) {
    frames_[k] = frames_[k + 1];
    std::swap(preintegration_[k], preintegration_[k + 1]);
    imu_ok_[k] = imu_ok_[k + 1];
  }
  --count_;
}

void WindowState::slideSecondNewest() {
  const int newest = count_ - 1;
  preintegration_[newest - 1]->append(*preintegration_[newest]);
  imu_ok_[newest - 1] = imu_ok_[newest - 1] && imu_ok_[newest];
  frames_[newest - 1] = frames_[newest];
  --count_;
}

void WindowState::repropagateWhereBiasMoved(double accel_threshold, double gyro_threshold) {
  for (int j = 1; j < count_; ++j) {
    ImuPreintegration& p = *preintegration_[j];
    const FrameState& start = frames_[j - 1];
    if ((start.accel_bias - p.linearizedAccelBias()).norm() > accel_threshold ||
        (start.gyro_bias - p.linearizedGyroBias()).norm() > gyro_threshold) {
      p.repropagate(start.accel_bias, start.gyro_bias);
    }
  }
}

WindowGeometry WindowState::geometry() const {
  geometry_p_.resize(frames_.size());
  geometry_q_.resize(frames_.size());
  for (std::size_t k = 0; k < frames_.size(); ++k) {
    geometry_p_[k] = frames_[k].T_world_body.p;
    geometry_q_[k] = frames_[k].T_world_body.q;
  }
  WindowGeometry g;
  g.P = geometry_p_.data();
  g.Q = geometry_q_.data();
  for (int c = 0; c < 2; ++c) {
    g.t_bc[c] = T_body_cam_[c].p;
    g.R_bc[c] = T_body_cam_[c].q.toRotationMatrix();
  }
  return g;
}

}  // namespace supervins

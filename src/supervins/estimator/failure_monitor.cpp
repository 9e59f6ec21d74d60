#include "supervins/estimator/failure_monitor.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/so3.h"

namespace supervins {

std::string FailureMonitor::checkTracks(const WindowState& state, int k, const FeatureManager& features) {
  const auto& f = config_->failure;
  const TimestampNs t = state.frame(k).t;
  const int tracked = features.trackedLandmarksIn(k);
  if (tracked >= f.min_tracked_features) {
    frames_without_tracks_ = 0;
  } else if (frames_without_tracks_++ == 0) {
    no_tracks_since_ = t;
  }
  // With the IMU the window's states ride through a visual outage on the IMU factors alone for
  // up to max_seconds_without_tracks; without it nothing carries them.
  const bool too_long = config_->use_imu ? frames_without_tracks_ > 0 &&
                                               toSeconds(t - no_tracks_since_) > f.max_seconds_without_tracks
                                         : frames_without_tracks_ > f.max_frames_without_tracks;
  if (!too_long) return {};
  return fmt::format("only {} tracked landmarks for {} frames, {:.2f} s (need {})", tracked, frames_without_tracks_,
                     toSeconds(t - no_tracks_since_), f.min_tracked_features);
}

std::string FailureMonitor::checkJump(const FrameState& s) const {
  const auto& f = config_->failure;
  const double jump = (s.T_world_body.p - last_output_.T_world_body.p).norm();
  if (jump > f.max_translation_jump) {
    return fmt::format("position jumped {:.2f} m in one frame (> {:.2f})", jump, f.max_translation_jump);
  }
  const double dz = std::abs(s.T_world_body.p.z() - last_output_.T_world_body.p.z());
  if (dz > f.max_vertical_jump) {
    return fmt::format("height jumped {:.2f} m in one frame (> {:.2f})", dz, f.max_vertical_jump);
  }
  const double angle = so3::angleBetween(s.T_world_body.q, last_output_.T_world_body.q) * 180.0 / M_PI;
  if (angle > f.max_rotation_jump_deg) {
    return fmt::format("orientation jumped {:.1f} deg in one frame (> {:.1f})", angle, f.max_rotation_jump_deg);
  }
  return {};
}

std::string FailureMonitor::detect(const WindowState& state, int k, const FeatureManager& features) {
  const auto& f = config_->failure;
  std::string why = checkTracks(state, k, features);
  if (!why.empty()) return why;
  const FrameState& s = state.frame(k);
  if (config_->use_imu) {
    if (s.accel_bias.norm() > f.max_accel_bias) {
      return fmt::format("accelerometer bias {:.2f} m/s^2 > {:.2f}", s.accel_bias.norm(), f.max_accel_bias);
    }
    if (s.gyro_bias.norm() > f.max_gyro_bias) {
      return fmt::format("gyroscope bias {:.2f} rad/s > {:.2f}", s.gyro_bias.norm(), f.max_gyro_bias);
    }
  }
  if (!s.T_world_body.p.allFinite() || !s.T_world_body.q.coeffs().allFinite() || !s.velocity.allFinite()) {
    return "non-finite state";
  }
  if (config_->use_imu && s.velocity.norm() > f.max_speed) {
    return fmt::format("speed {:.1f} m/s > failure.max_speed {:.1f}", s.velocity.norm(), f.max_speed);
  }
  return have_last_output_ ? checkJump(s) : std::string{};
}

bool FailureMonitor::plausible(const FrameState& s) const {
  constexpr double kFarthest = 1e6;  // [m] no odometry run leaves a 1000 km radius
  return s.T_world_body.p.allFinite() && s.T_world_body.q.coeffs().allFinite() && s.velocity.allFinite() &&
         s.T_world_body.p.norm() < kFarthest && s.velocity.norm() <= config_->failure.max_speed;
}

std::string FailureMonitor::enter(const std::string& reason, TimestampNs now, const ImuPreintegration* interval,
                                  const WindowState& state) {
  if (have_last_output_) {
    dead_reckoning_ = last_output_;
    if (config_->use_imu && interval != nullptr) {
      supervins::propagate(dead_reckoning_, *interval, gravity_);
    } else {
      dead_reckoning_.T_world_body.p += dead_reckoning_.velocity * toSeconds(now - last_output_.t);
    }
  } else if (state.count() > 0) {
    dead_reckoning_ = state.frame(state.count() - 1);
    dead_reckoning_.t = now;
  }
  // Never carry on from a state no vehicle can be in (a diverged solve): hold the last good one.
  if (!plausible(dead_reckoning_) && have_last_output_) {
    dead_reckoning_ = last_output_;
    dead_reckoning_.velocity.setZero();
  }
  dead_reckoning_.t = now;
  const bool biases_sane = dead_reckoning_.accel_bias.norm() <= config_->failure.max_accel_bias &&
                           dead_reckoning_.gyro_bias.norm() <= config_->failure.max_gyro_bias;
  initial_ba_ = biases_sane ? dead_reckoning_.accel_bias : Eigen::Vector3d::Zero();
  initial_bg_ = biases_sane ? dead_reckoning_.gyro_bias : Eigen::Vector3d::Zero();
  if (!biases_sane) dead_reckoning_.accel_bias = dead_reckoning_.gyro_bias = Eigen::Vector3d::Zero();
  if (!reinitialising_) failure_t_ = now;
  reinitialising_ = true;
  return fmt::format("failure: {}; re-initialising", reason);
}

void FailureMonitor::carry(const ImuPreintegration& interval, TimestampNs t) {
  if (toSeconds(t - failure_t_) <= config_->failure.max_dead_reckoning_s) {
    supervins::propagate(dead_reckoning_, interval, gravity_);
  } else {
    dead_reckoning_.velocity.setZero();  // held: the IMU alone has drifted too far to be worth following
  }
  dead_reckoning_.t = t;
}

void FailureMonitor::coast(TimestampNs t) {
  dead_reckoning_.T_world_body.p += dead_reckoning_.velocity * toSeconds(t - dead_reckoning_.t);
  dead_reckoning_.t = t;
}

void FailureMonitor::recordOutput(const FrameState& s) {
  last_output_ = s;
  have_last_output_ = true;
}

void FailureMonitor::reset() {
  resetWindow();
  reinitialising_ = false;
  have_last_output_ = false;
  initial_ba_.setZero();
  initial_bg_.setZero();
}

}  // namespace supervins

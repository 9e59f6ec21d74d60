#pragma once
// Failure detection and recovery of the sliding window (VINS-Fusion's failureDetection, with
// OpenVINS-style bounds): after each solve, whether the newest state is still one a vehicle can
// be in (tracked landmarks, biases, speed, jumps against the last output); on a failure the last
// good state is carried by the IMU (dead reckoning) while a new window initialises, and the
// biases it had are handed to the new window when they are sane.

#include <string>

#include <Eigen/Core>

#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/estimator/window_state.h"

namespace supervins {

class FailureMonitor {
 public:
  /// `config` must outlive the monitor.
  explicit FailureMonitor(const EstimatorConfig& config)
      : config_(&config), gravity_(0.0, 0.0, -config.g_norm) {}

  /// Why slot k (just solved) has failed, or empty. Counts the frames without enough tracks.
  std::string detect(const WindowState& state, int k, const FeatureManager& features);

  /// Enters recovery at time `now`: the dead-reckoned state starts from the last output carried
  /// over `interval` (the pre-integration from the last output to now), or at constant velocity
  /// when there is none (an IMU gap, nullptr); from the newest slot when nothing was output yet.
  /// Never from a state no vehicle can be in: the last good one is held instead. Returns the
  /// event text. The caller restarts the window.
  std::string enter(const std::string& reason, TimestampNs now, const ImuPreintegration* interval,
                    const WindowState& state);

  /// While recovering: carries the dead-reckoned state over the interval to frame time t (held
  /// still once failure.max_dead_reckoning_s have passed since the failure).
  void carry(const ImuPreintegration& interval, TimestampNs t);
  /// While recovering, across an IMU gap: carries it at constant velocity to t.
  void coast(TimestampNs t);
  /// Recovery ends (the window re-initialised).
  void recovered() { reinitialising_ = false; }

  /// The state reported for a tracked frame: the reference of the jump checks and of recovery.
  void recordOutput(const FrameState& s);

  /// Whether a state is one a vehicle can be in: finite, within 1000 km, below failure.max_speed.
  bool plausible(const FrameState& s) const;

  /// A new window: the count of frames without tracks starts again.
  void resetWindow() { frames_without_tracks_ = 0; }
  /// A new run: not recovering, nothing output, zero initial biases.
  void reset();

  bool reinitialising() const { return reinitialising_; }
  TimestampNs failureTime() const { return failure_t_; }
  const FrameState& deadReckoning() const { return dead_reckoning_; }
  bool hasLastOutput() const { return have_last_output_; }
  const FrameState& lastOutput() const { return last_output_; }
  /// Biases for the first frame of a new window (those of the failed one when sane, else zero).
  const Eigen::Vector3d& initialAccelBias() const { return initial_ba_; }
  const Eigen::Vector3d& initialGyroBias() const { return initial_bg_; }

 private:
  /// The reason of a too-long run of frames with fewer than failure.min_tracked_features, or empty.
  std::string checkTracks(const WindowState& state, int k, const FeatureManager& features);
  /// The reason of a jump of slot k against the last output, or empty.
  std::string checkJump(const FrameState& s) const;

  const EstimatorConfig* config_;
  Eigen::Vector3d gravity_;
  int frames_without_tracks_ = 0;
  TimestampNs no_tracks_since_ = 0;  // the first frame of the current run of frames without tracks
  bool reinitialising_ = false;
  TimestampNs failure_t_ = 0;
  FrameState dead_reckoning_;  // last good state propagated by the IMU while re-initialising
  FrameState last_output_;
  bool have_last_output_ = false;
  Eigen::Vector3d initial_ba_ = Eigen::Vector3d::Zero(), initial_bg_ = Eigen::Vector3d::Zero();
};

}  // namespace supervins

#pragma once
// Initialisation of the sliding window (OpenVINS' initialiser, VINS-Fusion's initialStructure):
// stereo(-inertial) from PnP poses against triangulated landmarks, or monocular-inertial from a
// visual SfM of the window aligned with the IMU pre-integrations (gyro bias, velocities,
// gravity, scale). On success the window states are metric and gravity aligned and the caller
// starts tracking; the helpers below are shared with tracking and recovery.

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/feature_manager.h"
#include "supervins/estimator/imu_buffer.h"
#include "supervins/estimator/visual_inertial_alignment.h"
#include "supervins/estimator/window_sfm.h"
#include "supervins/estimator/window_state.h"

namespace supervins {

/// Orientation from the mean accelerometer reading over the second before `t_imu` (gravity),
/// yaw zero; identity without readings.
Eigen::Quaterniond gravityAlignedOrientation(const ImuBuffer& imu, TimestampNs t_imu);

/// PnP of slot k's cam0 against the landmarks triangulated from earlier anchors (initial guess:
/// the current state); false (state untouched) with fewer than 6 or when PnP fails.
bool poseByPnP(WindowState& state, int k, const FeatureManager& features);

/// Applies a yaw rotation + translation to the whole window so that slot k coincides with
/// `target` (re-anchoring after a re-initialisation; gravity alignment is untouched).
void anchorTo(WindowState& state, int k, const FrameState& target);

class WindowInitialiser {
 public:
  /// `config` must outlive the initialiser.
  explicit WindowInitialiser(const EstimatorConfig& config) : config_(&config) {}

  /// One frame (the newest slot) of a window being initialised: stereo refines its pose by PnP
  /// and triangulates, and both try to initialise once the window is full (monocular: when it
  /// spans init.min_window_span and the last try is init.min_seconds_between_tries old).
  /// Returns whether the window is initialised; `event` gets what happened when it was tried.
  bool step(WindowState& state, FeatureManager& features, TimestampNs t, std::string& event);

  /// A new window: the next full window is tried at once.
  void reset() { tried_ = false; }

 private:
  bool initialiseStereo(WindowState& state, const FeatureManager& features, std::string& message);
  bool initialiseMonocular(WindowState& state, FeatureManager& features, std::string& message);
  /// The reference frame for monocular SfM: the oldest with enough shared features and
  /// parallax to the newest and a relative pose; -1 (and `why`) when there is none.
  int sfmReference(const FeatureManager& features, int newest, const SfmOptions& options, Eigen::Matrix3d& R_rel,
                   Eigen::Vector3d& t_rel, std::string& why);
  /// Writes the aligned SfM frames into the window: metric, gravity aligned, the oldest frame
  /// at the origin with zero yaw.
  void applyAlignment(WindowState& state, const std::vector<AlignmentFrame>& frames, const AlignmentResult& aligned,
                      const Eigen::Vector3d& gyro_bias) const;
  bool excitedEnough(const WindowState& state, double min_std, std::string& why) const;
  void estimateGyroBias(WindowState& state) const;

  const EstimatorConfig* config_;
  bool tried_ = false;
  TimestampNs last_try_ = 0;
  // Scratch buffers reused across tries.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> corr_;
  std::vector<SfmTrack> sfm_tracks_;
};

}  // namespace supervins

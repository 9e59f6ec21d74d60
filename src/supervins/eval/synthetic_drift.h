#pragma once
// A ground-truth path and an estimate of it that drifts as odometry does (random-walk
// position and yaw drift, white noise, a different world origin and heading). Used by the
// demo before a full SLAM run exists, and by tests of the evaluation itself.

#include <cstdint>

#include "supervins/common/pose.h"

namespace supervins::eval {

struct SyntheticDriftOptions {
  double duration_s = 60.0;
  double rate_hz = 20.0;
  std::uint32_t seed = 1;
  double position_noise_m = 0.01;             ///< white noise per pose
  double position_drift_m_per_sqrt_s = 0.02;  ///< random-walk drift density
  double yaw_drift_deg_per_sqrt_s = 0.1;
  /// The estimate's world frame is offset by this yaw and translation from ground truth.
  double frame_yaw_deg = 35.0;
  double frame_offset_m = 2.0;
};

struct SyntheticTrajectories {
  Trajectory ground_truth;
  Trajectory estimate;
};

/// A smooth Lissajous flight through a 6 x 4 x 1.5 m volume with a turning heading.
SyntheticTrajectories makeSyntheticDrift(const SyntheticDriftOptions& options);

}  // namespace supervins::eval

#pragma once
// A smooth flight used when no real trajectory is available: a Lissajous figure at about
// 0.5 m/s around the origin at 1.5 m height, with the camera (body z, as in EuRoC's rig) looking
// roughly horizontally and slowly sweeping through every heading, body x up, gentle pitch and
// roll. It is sampled like a real ground truth and then fitted with the same splines.

#include "supervins/common/pose.h"

namespace supervins::sim {

struct ProceduralPathOptions {
  double amplitude_x_m = 1.6;  ///< half the extent along x
  double amplitude_y_m = 1.6;  ///< half the extent along y
  double amplitude_z_m = 0.3;  ///< half the height variation
  double height_m = 1.5;       ///< mean height above the floor (the floor is z = 0)
  double rate_hz = 200.0;      ///< sample rate of the generated poses
};

/// Poses T_world_body at `rate_hz` covering [0, duration_s] (stamps from t0).
Trajectory proceduralTrajectory(double duration_s, TimestampNs t0, const ProceduralPathOptions& options = {});

}  // namespace supervins::sim

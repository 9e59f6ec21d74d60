#pragma once
// The set-up shared by the closed-loop estimator tests on the synthetic harness: the
// estimator's config for a sequence, and the noise of the "noisy" runs.

#include <Eigen/Core>

#include "supervins/estimator/estimator_config.h"
#include "supervins/imu/imu_noise.h"
#include "synthetic_vio.h"

namespace supervins::test {

/// The estimator for a synthetic sequence (its cameras, extrinsics and gravity), deterministic:
/// only the iteration caps bound the solves (a wall-clock budget would make the result depend
/// on the load of the machine running the test).
inline EstimatorConfig deterministicConfigFor(const SyntheticVio& vio, bool stereo) {
  EstimatorConfig c;
  c.num_cameras = stereo ? 2 : 1;
  c.T_body_cam = vio.T_body_cam;
  c.g_norm = vio.motion.g;
  c.max_solver_time = 10.0;
  c.init.max_ba_seconds = 10.0;
  return c;
}

/// Noise of the synthetic runs: 0.5 px on features (a good KLT on a sharp image), EuRoC's
/// datasheet IMU noise at 200 Hz and constant biases; the estimator is told VINS-Fusion's
/// inflated EuRoC values (EstimatorConfig's defaults).
inline SyntheticVioOptions noisyVioOptions(bool stereo) {
  SyntheticVioOptions o;
  o.stereo = stereo;
  o.pixel_noise = 0.5;
  o.imu_noise = ImuNoise::fromDensities(2.0e-3, 1.7e-4, 3.0e-3, 2.0e-5, o.imu_rate);
  o.accel_bias = Eigen::Vector3d(0.05, -0.08, 0.1);
  o.gyro_bias = Eigen::Vector3d(0.003, -0.002, 0.004);
  return o;
}

}  // namespace supervins::test

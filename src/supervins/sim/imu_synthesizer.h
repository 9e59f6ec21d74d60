#pragma once
// IMU measurements and ground-truth states from the body motion. The IMU frame is the body
// frame (EuRoC's imu0 T_BS is the identity). Each sample is the exact instantaneous value
//   omega_m = omega_body + b_g + n_g,   f_m = R_wb^T (a_world - g_world) + b_a + n_a,
// with discrete white noise of std sigma / sqrt(dt) and biases that random-walk with std
// sigma_b * sqrt(dt) per step (the Kalibr / EuRoC convention for the densities).

#include <cstdint>
#include <vector>

#include "supervins/io/sensor_data.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/sim/body_motion.h"

namespace supervins::sim {

struct ImuNoiseConfig {
  bool enabled = true;  ///< false: exact, noise-free and bias-free measurements
  /// Densities of EuRoC's imu0/sensor.yaml (ADIS16448).
  double gyroscope_noise_density = 1.6968e-04;  ///< rad / s / sqrt(Hz)
  double gyroscope_random_walk = 1.9393e-05;    ///< rad / s^2 / sqrt(Hz)
  double accelerometer_noise_density = 2.0e-3;  ///< m / s^2 / sqrt(Hz)
  double accelerometer_random_walk = 3.0e-3;    ///< m / s^3 / sqrt(Hz)
  /// Std of each axis of the initial biases, drawn once per seed. EuRoC's ground-truth biases
  /// are of this size (|b_g| ~ 0.02-0.08 rad/s, |b_a| ~ 0.03-0.15 m/s^2 on V1_01).
  double initial_gyro_bias_std = 0.01;   ///< rad / s
  double initial_accel_bias_std = 0.05;  ///< m / s^2
};

struct ImuTiming {
  TimestampNs start = 0;           ///< stamp of sample 0, at simulation time 0
  TimestampNs period = 5'000'000;  ///< 200 Hz
  std::size_t count = 0;
};

struct SyntheticImu {
  std::vector<ImuSample> samples;
  /// One state per sample: pose, velocity and the biases in effect for that sample.
  std::vector<GroundTruthState> ground_truth;
};

SyntheticImu synthesizeImu(const BodyMotion& motion, const ImuTiming& timing, const ImuNoiseConfig& noise,
                           double gravity, std::uint64_t seed);

}  // namespace supervins::sim

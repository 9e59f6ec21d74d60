#include "supervins/sim/imu_synthesizer.h"

#include <cmath>

#include "supervins/sim/counter_rng.h"

namespace supervins::sim {

namespace {

Eigen::Vector3d normalVector(CounterRng& rng) {
  const double x = rng.normal();
  const double y = rng.normal();
  const double z = rng.normal();
  return {x, y, z};
}

}  // namespace

SyntheticImu synthesizeImu(const BodyMotion& motion, const ImuTiming& timing, const ImuNoiseConfig& noise,
                           double gravity, std::uint64_t seed) {
  const double dt = toSeconds(timing.period);
  const Eigen::Vector3d g_world(0.0, 0.0, -gravity);
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  if (noise.enabled) {
    CounterRng rng(seed, RandomStream::kInitialBias, 0);
    gyro_bias = noise.initial_gyro_bias_std * normalVector(rng);
    accel_bias = noise.initial_accel_bias_std * normalVector(rng);
  }
  const double gyro_white = noise.gyroscope_noise_density / std::sqrt(dt);
  const double accel_white = noise.accelerometer_noise_density / std::sqrt(dt);
  const double gyro_walk = noise.gyroscope_random_walk * std::sqrt(dt);
  const double accel_walk = noise.accelerometer_random_walk * std::sqrt(dt);

  SyntheticImu out;
  out.samples.reserve(timing.count);
  out.ground_truth.reserve(timing.count);
  for (std::size_t k = 0; k < timing.count; ++k) {
    const TimestampNs offset = static_cast<TimestampNs>(k) * timing.period;
    const double t = toSeconds(offset);
    const BodyState s = motion.state(t);
    const Eigen::Matrix3d R_wb = s.orientation.toRotationMatrix();

    ImuSample sample;
    sample.t = timing.start + offset;
    sample.gyro = s.angular_velocity;
    sample.accel = R_wb.transpose() * (s.acceleration - g_world);

    GroundTruthState state;
    state.pose.t = sample.t;
    state.pose.p = s.position;
    state.pose.q = s.orientation;
    state.velocity = s.velocity;
    state.has_velocity_and_biases = true;

    if (noise.enabled) {
      CounterRng rng(seed, RandomStream::kImuNoise, k);
      sample.gyro += gyro_bias + gyro_white * normalVector(rng);
      sample.accel += accel_bias + accel_white * normalVector(rng);
      state.gyro_bias = gyro_bias;
      state.accel_bias = accel_bias;
      gyro_bias += gyro_walk * normalVector(rng);
      accel_bias += accel_walk * normalVector(rng);
    }
    out.samples.push_back(sample);
    out.ground_truth.push_back(state);
  }
  return out;
}

}  // namespace supervins::sim

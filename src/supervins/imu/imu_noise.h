#pragma once
// IMU noise model with the meaning VINS-Fusion gives its config keys (`acc_n`, `gyr_n`,
// `acc_w`, `gyr_w`), so that its tuned config files keep their behaviour: each value is the
// standard deviation of the noise of ONE sample, not a continuous-time density (a continuous
// density sigma [unit/sqrt(Hz)] at sample rate f corresponds to sigma * sqrt(f), fromDensities).
// Pre-integration propagates n^2 per sample interval for the readings and (w dt)^2 per interval
// for the bias walks. (VINS-Fusion propagates half the reading variance, as if the two readings
// of a midpoint step were independent; the same config values give 2x its reading covariance.)

#include <cmath>

namespace supervins {

struct ImuNoise {
  /// Accelerometer noise per sample [m/s^2]. Default: VINS-Fusion's EuRoC value, about 3.5x the
  /// datasheet density 2e-3 m/s^2/sqrt(Hz) at 200 Hz (inflated to absorb vibration).
  double acc_n = 0.1;
  /// Gyroscope noise per sample [rad/s].
  double gyr_n = 0.01;
  /// Accelerometer bias random-walk driving noise per sample [m/s^3].
  double acc_w = 0.001;
  /// Gyroscope bias random-walk driving noise per sample [rad/s^2].
  double gyr_w = 0.0001;

  /// From continuous-time densities (as in a Kalibr / EuRoC sensor.yaml) at `rate_hz`.
  static ImuNoise fromDensities(double acc_density, double gyr_density, double acc_walk_density,
                                double gyr_walk_density, double rate_hz) {
    const double s = std::sqrt(rate_hz);
    return ImuNoise{acc_density * s, gyr_density * s, acc_walk_density * s, gyr_walk_density * s};
  }
};

}  // namespace supervins

#pragma once
// IMU pre-integration between two frames (Forster et al. 2017, in VINS-Mono's midpoint form):
// the relative motion dp, dq, dv expressed in the first frame's body axes, independent of the
// first frame's pose and velocity, with
//   - the Jacobian of (dp, dq, dv) w.r.t. the biases, so that a small bias change is applied to
//     first order without re-integrating, and
//   - the covariance of the error state, propagated from the per-sample noise (ImuNoise).
// When the bias estimate moves far from the linearisation point the caller re-propagates.
//
// Error-state order (15): dp, dtheta (right perturbation: dq_true = dq * Exp(dtheta)), dv,
// d(accel bias), d(gyro bias).

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/imu/imu_noise.h"

namespace supervins {

class ImuPreintegration {
 public:
  using Vector3 = Eigen::Vector3d;
  using Matrix15 = Eigen::Matrix<double, 15, 15>;
  using Vector15 = Eigen::Matrix<double, 15, 1>;

  static constexpr int kP = 0;
  static constexpr int kR = 3;
  static constexpr int kV = 6;
  static constexpr int kBa = 9;
  static constexpr int kBg = 12;

  /// One raw sample as integrated: the interval that ends at it and its readings.
  struct Sample {
    double dt = 0.0;
    Vector3 accel = Vector3::Zero();
    Vector3 gyro = Vector3::Zero();
  };

  struct Delta {
    Vector3 p = Vector3::Zero();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Vector3 v = Vector3::Zero();
  };

  ImuPreintegration() = default;
  ImuPreintegration(const ImuNoise& noise, const Vector3& accel0, const Vector3& gyro0, const Vector3& accel_bias,
                    const Vector3& gyro_bias) {
    reset(noise, accel0, gyro0, accel_bias, gyro_bias);
  }

  /// Starts an empty integration at the readings `accel0`, `gyro0` (the sample at the first
  /// frame's time), linearised at the given biases. Keeps the sample buffer's capacity.
  void reset(const ImuNoise& noise, const Vector3& accel0, const Vector3& gyro0, const Vector3& accel_bias,
             const Vector3& gyro_bias);

  /// Integrates the interval [previous sample, this one] of length dt > 0 with the midpoint rule.
  void integrate(double dt, const Vector3& accel, const Vector3& gyro);

  /// Appends another integration that starts where this one ends (its samples are integrated
  /// here at this one's linearisation point): used when a frame is dropped from the window.
  void append(const ImuPreintegration& next);

  /// Re-integrates all samples linearised at new biases (when the estimate moved far from the
  /// linearisation point, first-order correction is no longer accurate).
  void repropagate(const Vector3& accel_bias, const Vector3& gyro_bias);

  /// The deltas corrected to first order for biases (accel_bias, gyro_bias).
  Delta corrected(const Vector3& accel_bias, const Vector3& gyro_bias) const;

  /// The state at the end of the interval predicted from the state at its start; gravity is the
  /// world gravity vector (0, 0, -g) and the biases are the linearisation point's.
  void predict(const Vector3& p_i, const Eigen::Quaterniond& q_i, const Vector3& v_i, const Vector3& gravity,
               Vector3& p_j, Eigen::Quaterniond& q_j, Vector3& v_j) const;

  /// The 15-dim residual between two states (the IMU factor's residual before whitening):
  /// position, rotation (2 * vec(dq_corr^-1 * q_i^-1 * q_j)), velocity, bias differences.
  Vector15 residual(const Vector3& p_i, const Eigen::Quaterniond& q_i, const Vector3& v_i, const Vector3& ba_i,
                    const Vector3& bg_i, const Vector3& p_j, const Eigen::Quaterniond& q_j, const Vector3& v_j,
                    const Vector3& ba_j, const Vector3& bg_j, const Vector3& gravity) const;

  double sumDt() const { return sum_dt_; }
  const Delta& delta() const { return delta_; }
  const Matrix15& jacobian() const { return jacobian_; }
  const Matrix15& covariance() const { return covariance_; }
  /// Upper-triangular S with S^T S = covariance^-1 (whitens the residual).
  const Matrix15& sqrtInformation() const;
  const Vector3& linearizedAccelBias() const { return accel_bias_; }
  const Vector3& linearizedGyroBias() const { return gyro_bias_; }
  const std::vector<Sample>& samples() const { return samples_; }
  const Vector3& firstAccel() const { return accel0_; }
  const Vector3& firstGyro() const { return gyro0_; }
  const Vector3& lastAccel() const { return accel_last_; }
  const Vector3& lastGyro() const { return gyro_last_; }
  const ImuNoise& noise() const { return noise_; }

 private:
  void propagate(double dt, const Vector3& accel1, const Vector3& gyro1);

  ImuNoise noise_;
  Vector3 accel0_ = Vector3::Zero();
  Vector3 gyro0_ = Vector3::Zero();
  Vector3 accel_last_ = Vector3::Zero();
  Vector3 gyro_last_ = Vector3::Zero();
  Vector3 accel_bias_ = Vector3::Zero();
  Vector3 gyro_bias_ = Vector3::Zero();

  double sum_dt_ = 0.0;
  Delta delta_;
  Matrix15 jacobian_ = Matrix15::Identity();
  Matrix15 covariance_ = Matrix15::Zero();
  mutable Matrix15 sqrt_information_ = Matrix15::Identity();
  mutable bool sqrt_information_valid_ = false;

  std::vector<Sample> samples_;
};

}  // namespace supervins

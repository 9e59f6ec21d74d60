#include "supervins/imu/imu_preintegration.h"

#include <Eigen/Cholesky>

#include "supervins/common/so3.h"

namespace supervins {

void ImuPreintegration::reset(const ImuNoise& noise, const Vector3& accel0, const Vector3& gyro0,
                              const Vector3& accel_bias, const Vector3& gyro_bias) {
  noise_ = noise;
  accel0_ = accel_last_ = accel0;
  gyro0_ = gyro_last_ = gyro0;
  accel_bias_ = accel_bias;
  gyro_bias_ = gyro_bias;
  sum_dt_ = 0.0;
  delta_ = Delta{};
  jacobian_.setIdentity();
  covariance_.setZero();
  sqrt_information_valid_ = false;
  samples_.clear();
}

void ImuPreintegration::integrate(double dt, const Vector3& accel, const Vector3& gyro) {
  samples_.push_back(Sample{dt, accel, gyro});
  propagate(dt, accel, gyro);
}

void ImuPreintegration::append(const ImuPreintegration& next) {
  for (const Sample& s : next.samples_) integrate(s.dt, s.accel, s.gyro);
}

void ImuPreintegration::repropagate(const Vector3& accel_bias, const Vector3& gyro_bias) {
  accel_bias_ = accel_bias;
  gyro_bias_ = gyro_bias;
  accel_last_ = accel0_;
  gyro_last_ = gyro0_;
  sum_dt_ = 0.0;
  delta_ = Delta{};
  jacobian_.setIdentity();
  covariance_.setZero();
  sqrt_information_valid_ = false;
  for (const Sample& s : samples_) propagate(s.dt, s.accel, s.gyro);
}

// Midpoint step. Linearising the true deltas (R_true = R Exp(dtheta)) around the nominal ones
// gives x_{k+1} = F x_k + G n with the noise n = [n_a0, n_g0, n_a1, n_g1, n_ba, n_bg]; the
// derivation follows VINS-Mono's supplementary material, with the exact Exp/Jr where VINS uses
// their first-order forms.
void ImuPreintegration::propagate(double dt, const Vector3& accel1, const Vector3& gyro1) {
  using Matrix3 = Eigen::Matrix3d;
  const Vector3 omega = 0.5 * (gyro_last_ + gyro1) - gyro_bias_;
  const Vector3 rotvec = omega * dt;
  const Eigen::Quaterniond step = so3::exp(rotvec);
  const Matrix3 R0 = delta_.q.toRotationMatrix();
  const Eigen::Quaterniond q1 = (delta_.q * step).normalized();
  const Matrix3 R1 = q1.toRotationMatrix();
  const Vector3 a0_body = accel_last_ - accel_bias_;
  const Vector3 a1_body = accel1 - accel_bias_;
  const Vector3 a_mid = 0.5 * (R0 * a0_body + R1 * a1_body);

  delta_.p += delta_.v * dt + 0.5 * a_mid * dt * dt;
  delta_.v += a_mid * dt;
  delta_.q = q1;
  sum_dt_ += dt;

  const Matrix3 step_T = step.toRotationMatrix().transpose();
  const Matrix3 Jr = so3::rightJacobian(rotvec);
  const Matrix3 R0_a0x = R0 * so3::skew(a0_body);
  const Matrix3 R1_a1x = R1 * so3::skew(a1_body);

  // d(a_mid)/d(state) pieces; v gets them times dt, p times dt^2 / 2.
  const Matrix3 dA_dtheta = -0.5 * (R0_a0x + R1_a1x * step_T);
  const Matrix3 dA_dba = -0.5 * (R0 + R1);
  const Matrix3 dA_dbg = 0.5 * R1_a1x * Jr * dt;

  Matrix15 F = Matrix15::Identity();
  F.block<3, 3>(kP, kR) = dA_dtheta * (0.5 * dt * dt);
  F.block<3, 3>(kP, kV) = Matrix3::Identity() * dt;
  F.block<3, 3>(kP, kBa) = dA_dba * (0.5 * dt * dt);
  F.block<3, 3>(kP, kBg) = dA_dbg * (0.5 * dt * dt);
  F.block<3, 3>(kR, kR) = step_T;
  F.block<3, 3>(kR, kBg) = -Jr * dt;
  F.block<3, 3>(kV, kR) = dA_dtheta * dt;
  F.block<3, 3>(kV, kBa) = dA_dba * dt;
  F.block<3, 3>(kV, kBg) = dA_dbg * dt;

  // Noise Jacobian (15 x 18); each gyro reading enters half of the midpoint rate.
  Eigen::Matrix<double, 15, 18> G = Eigen::Matrix<double, 15, 18>::Zero();
  const Matrix3 dA_dng = -0.25 * R1_a1x * Jr * dt;  // a1 depends on theta_1, which the gyro noise moves
  G.block<3, 3>(kP, 0) = 0.25 * R0 * dt * dt;
  G.block<3, 3>(kP, 3) = dA_dng * (0.5 * dt * dt);
  G.block<3, 3>(kP, 6) = 0.25 * R1 * dt * dt;
  G.block<3, 3>(kP, 9) = dA_dng * (0.5 * dt * dt);
  G.block<3, 3>(kR, 3) = 0.5 * Jr * dt;
  G.block<3, 3>(kR, 9) = 0.5 * Jr * dt;
  G.block<3, 3>(kV, 0) = 0.5 * R0 * dt;
  G.block<3, 3>(kV, 3) = dA_dng * dt;
  G.block<3, 3>(kV, 6) = 0.5 * R1 * dt;
  G.block<3, 3>(kV, 9) = dA_dng * dt;
  G.block<3, 3>(kBa, 12) = Matrix3::Identity() * dt;
  G.block<3, 3>(kBg, 15) = Matrix3::Identity() * dt;

  // Each reading enters two consecutive midpoint steps (as the end of one and the start of the
  // next), so summed over an interval every reading counts once with full weight. Modelling the
  // two readings of a step as independent with variance 2 n^2 reproduces that total (n^2 per
  // step); with n^2 each (VINS-Fusion's choice) the covariance comes out half the Monte Carlo
  // spread of readings with per-sample noise n.
  Eigen::Matrix<double, 18, 1> q_diag;
  const double an = 2.0 * noise_.acc_n * noise_.acc_n;
  const double gn = 2.0 * noise_.gyr_n * noise_.gyr_n;
  const double aw = noise_.acc_w * noise_.acc_w;
  const double gw = noise_.gyr_w * noise_.gyr_w;
  q_diag << an, an, an, gn, gn, gn, an, an, an, gn, gn, gn, aw, aw, aw, gw, gw, gw;

  jacobian_ = F * jacobian_;
  covariance_ = F * covariance_ * F.transpose() + G * q_diag.asDiagonal() * G.transpose();
  sqrt_information_valid_ = false;

  accel_last_ = accel1;
  gyro_last_ = gyro1;
}

ImuPreintegration::Delta ImuPreintegration::corrected(const Vector3& accel_bias, const Vector3& gyro_bias) const {
  const Vector3 dba = accel_bias - accel_bias_;
  const Vector3 dbg = gyro_bias - gyro_bias_;
  Delta d;
  d.p = delta_.p + jacobian_.block<3, 3>(kP, kBa) * dba + jacobian_.block<3, 3>(kP, kBg) * dbg;
  d.v = delta_.v + jacobian_.block<3, 3>(kV, kBa) * dba + jacobian_.block<3, 3>(kV, kBg) * dbg;
  d.q = (delta_.q * so3::exp(Vector3(jacobian_.block<3, 3>(kR, kBg) * dbg))).normalized();
  return d;
}

void ImuPreintegration::predict(const Vector3& p_i, const Eigen::Quaterniond& q_i, const Vector3& v_i,
                                const Vector3& gravity, Vector3& p_j, Eigen::Quaterniond& q_j, Vector3& v_j) const {
  const double T = sum_dt_;
  p_j = p_i + v_i * T + 0.5 * gravity * T * T + q_i * delta_.p;
  v_j = v_i + gravity * T + q_i * delta_.v;
  q_j = (q_i * delta_.q).normalized();
}

ImuPreintegration::Vector15 ImuPreintegration::residual(const Vector3& p_i, const Eigen::Quaterniond& q_i,
                                                        const Vector3& v_i, const Vector3& ba_i, const Vector3& bg_i,
                                                        const Vector3& p_j, const Eigen::Quaterniond& q_j,
                                                        const Vector3& v_j, const Vector3& ba_j, const Vector3& bg_j,
                                                        const Vector3& gravity) const {
  const Delta d = corrected(ba_i, bg_i);
  const double T = sum_dt_;
  const Eigen::Quaterniond q_i_inv = q_i.conjugate();
  Vector15 r;
  r.segment<3>(kP) = q_i_inv * (p_j - p_i - v_i * T - 0.5 * gravity * T * T) - d.p;
  r.segment<3>(kR) = 2.0 * (d.q.conjugate() * (q_i_inv * q_j)).vec();
  r.segment<3>(kV) = q_i_inv * (v_j - v_i - gravity * T) - d.v;
  r.segment<3>(kBa) = ba_j - ba_i;
  r.segment<3>(kBg) = bg_j - bg_i;
  return r;
}

const ImuPreintegration::Matrix15& ImuPreintegration::sqrtInformation() const {
  if (!sqrt_information_valid_) {
    // Symmetrise first: the propagated covariance is symmetric only to rounding.
    const Matrix15 cov = 0.5 * (covariance_ + covariance_.transpose());
    const Matrix15 information = cov.inverse();
    sqrt_information_ = Eigen::LLT<Matrix15>(0.5 * (information + information.transpose())).matrixU();
    sqrt_information_valid_ = true;
  }
  return sqrt_information_;
}

}  // namespace supervins

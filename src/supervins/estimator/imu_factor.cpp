#include "supervins/estimator/imu_factor.h"

#include <Eigen/Geometry>

#include "supervins/common/so3.h"

namespace supervins {

namespace {
using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;
using Quaternion = Eigen::Quaterniond;

// For a unit quaternion e = (w, v): d vec(e * [1, d/2]) / d(d) = (w I + [v]x) / 2 and
// d vec([1, u] * e) / du = w I - [v]x. Both appear (doubled) in the rotation residual's Jacobians.
Matrix3 rightProductJacobian(const Quaternion& e) { return e.w() * Matrix3::Identity() + so3::skew(Vector3(e.vec())); }
Matrix3 leftProductJacobian(const Quaternion& e) { return e.w() * Matrix3::Identity() - so3::skew(Vector3(e.vec())); }
}  // namespace

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  using P = ImuPreintegration;
  const Eigen::Map<const Vector3> Pi(parameters[0]);
  const Eigen::Map<const Quaternion> Qi(parameters[0] + 3);
  const Eigen::Map<const Vector3> Vi(parameters[1]);
  const Eigen::Map<const Vector3> Bai(parameters[1] + 3);
  const Eigen::Map<const Vector3> Bgi(parameters[1] + 6);
  const Eigen::Map<const Vector3> Pj(parameters[2]);
  const Eigen::Map<const Quaternion> Qj(parameters[2] + 3);
  const Eigen::Map<const Vector3> Vj(parameters[3]);
  const Eigen::Map<const Vector3> Baj(parameters[3] + 3);
  const Eigen::Map<const Vector3> Bgj(parameters[3] + 6);

  const double T = pre_->sumDt();
  const Matrix3 Ri_T = Qi.toRotationMatrix().transpose();
  const P::Matrix15& J = pre_->jacobian();
  const Vector3 dbg = Bgi - pre_->linearizedGyroBias();
  const Vector3 dq_correction = J.block<3, 3>(P::kR, P::kBg) * dbg;
  const P::Delta d = pre_->corrected(Bai, Bgi);
  const Quaternion Qi_inv_Qj = Qi.conjugate() * Qj;
  const Quaternion err = d.q.conjugate() * Qi_inv_Qj;  // rotation error, 2 vec() is the residual
  const Vector3 p_term = Ri_T * (Pj - Pi - Vi * T - 0.5 * gravity_ * T * T);
  const Vector3 v_term = Ri_T * (Vj - Vi - gravity_ * T);

  Eigen::Map<P::Vector15> r(residuals);
  r.segment<3>(P::kP) = p_term - d.p;
  r.segment<3>(P::kR) = 2.0 * err.vec();
  r.segment<3>(P::kV) = v_term - d.v;
  r.segment<3>(P::kBa) = Baj - Bai;
  r.segment<3>(P::kBg) = Bgj - Bgi;
  const P::Matrix15& S = pre_->sqrtInformation();
  r = S * r;

  if (jacobians == nullptr) return true;

  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 7, Eigen::RowMajor>> Jpi(jacobians[0]);
    Eigen::Matrix<double, 15, 6> A = Eigen::Matrix<double, 15, 6>::Zero();
    A.block<3, 3>(P::kP, 0) = -Ri_T;
    A.block<3, 3>(P::kP, 3) = so3::skew(p_term);
    // Qi Exp(d): err becomes [1, -R(dq^-1) d/2] * err.
    A.block<3, 3>(P::kR, 3) = -leftProductJacobian(err) * d.q.conjugate().toRotationMatrix();
    A.block<3, 3>(P::kV, 3) = so3::skew(v_term);
    Jpi.leftCols<6>() = S * A;
    Jpi.col(6).setZero();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>> Jsi(jacobians[1]);
    Eigen::Matrix<double, 15, 9> A = Eigen::Matrix<double, 15, 9>::Zero();
    A.block<3, 3>(P::kP, 0) = -Ri_T * T;
    A.block<3, 3>(P::kP, 3) = -J.block<3, 3>(P::kP, P::kBa);
    A.block<3, 3>(P::kP, 6) = -J.block<3, 3>(P::kP, P::kBg);
    // dq_corr = dq Exp(J_q_bg dbg): a gyro-bias step d moves it by Exp(Jr(J dbg) J d).
    A.block<3, 3>(P::kR, 6) =
        -leftProductJacobian(err) * so3::rightJacobian(dq_correction) * J.block<3, 3>(P::kR, P::kBg);
    A.block<3, 3>(P::kV, 0) = -Ri_T;
    A.block<3, 3>(P::kV, 3) = -J.block<3, 3>(P::kV, P::kBa);
    A.block<3, 3>(P::kV, 6) = -J.block<3, 3>(P::kV, P::kBg);
    A.block<3, 3>(P::kBa, 3) = -Matrix3::Identity();
    A.block<3, 3>(P::kBg, 6) = -Matrix3::Identity();
    Jsi = S * A;
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 7, Eigen::RowMajor>> Jpj(jacobians[2]);
    Eigen::Matrix<double, 15, 6> A = Eigen::Matrix<double, 15, 6>::Zero();
    A.block<3, 3>(P::kP, 0) = Ri_T;
    A.block<3, 3>(P::kR, 3) = rightProductJacobian(err);
    Jpj.leftCols<6>() = S * A;
    Jpj.col(6).setZero();
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>> Jsj(jacobians[3]);
    Eigen::Matrix<double, 15, 9> A = Eigen::Matrix<double, 15, 9>::Zero();
    A.block<3, 3>(P::kV, 0) = Ri_T;
    A.block<3, 3>(P::kBa, 3) = Matrix3::Identity();
    A.block<3, 3>(P::kBg, 6) = Matrix3::Identity();
    Jsj = S * A;
  }
  return true;
}

}  // namespace supervins

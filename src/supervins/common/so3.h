#pragma once
// SO(3) helpers on Eigen types: the exponential and logarithm maps, the skew matrix and the
// right Jacobian used by IMU pre-integration. Header-only because they sit on hot paths.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins::so3 {

template <typename T>
Eigen::Matrix<T, 3, 3> skew(const Eigen::Matrix<T, 3, 1>& v) {
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return m;
}

/// exp: rotation vector (axis * angle) to unit quaternion; exact to second order near zero.
template <typename T>
Eigen::Quaternion<T> exp(const Eigen::Matrix<T, 3, 1>& omega) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = omega.squaredNorm();
  if (theta_sq < T(1e-16)) {
    Eigen::Quaternion<T> q(T(1), omega.x() * T(0.5), omega.y() * T(0.5), omega.z() * T(0.5));
    return q.normalized();
  }
  const T theta = sqrt(theta_sq);
  const T half = theta * T(0.5);
  const T k = sin(half) / theta;
  return Eigen::Quaternion<T>(cos(half), omega.x() * k, omega.y() * k, omega.z() * k);
}

/// log: unit quaternion to rotation vector with angle in [0, pi].
template <typename T>
Eigen::Matrix<T, 3, 1> log(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  Eigen::Quaternion<T> q = q_in;
  if (q.w() < T(0)) q.coeffs() = -q.coeffs();
  const Eigen::Matrix<T, 3, 1> v = q.vec();
  const T sin_half = v.norm();
  if (sin_half < T(1e-10)) return v * (T(2) / q.w());
  const T theta = T(2) * atan2(sin_half, q.w());
  return v * (theta / sin_half);
}

/// Right Jacobian J_r(phi): exp(phi + d) ~= exp(phi) exp(J_r(phi) d).
inline Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() - 0.5 * W;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

/// Inverse of the right Jacobian.
inline Eigen::Matrix3d rightJacobianInverse(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * W;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + 0.5 * W +
         (1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta))) * W * W;
}

/// Rotation angle in radians between two orientations.
inline double angleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return log(Eigen::Quaterniond(a.inverse() * b)).norm();
}

}  // namespace supervins::so3

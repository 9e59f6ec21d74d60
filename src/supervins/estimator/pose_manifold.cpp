#include "supervins/estimator/pose_manifold.h"

#include "supervins/common/so3.h"

namespace supervins {

bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Vector3d> dp(delta);
  const Eigen::Map<const Eigen::Vector3d> dtheta(delta + 3);
  setPose(x_plus_delta, posePosition(x) + dp, poseRotation(x) * so3::exp(Eigen::Vector3d(dtheta)));
  return true;
}

bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topRows<6>().setIdentity();
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::Vector3d>{y_minus_x} = posePosition(y) - posePosition(x);
  Eigen::Map<Eigen::Vector3d>{y_minus_x + 3} = so3::log(Eigen::Quaterniond(poseRotation(x).conjugate() * poseRotation(y)));
  return true;
}

bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.leftCols<6>().setIdentity();
  return true;
}

}  // namespace supervins

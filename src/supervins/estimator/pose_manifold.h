#pragma once
// The manifold of a pose parameter block [p(3), q(4: x, y, z, w)] (Eigen's coefficient order),
// with right perturbations: x [+] (dp, dtheta) = (p + dp, q * Exp(dtheta)).
//
// Convention shared by every factor on poses ("lifted" Jacobian, as VINS-Fusion does): a
// factor reports its Jacobian w.r.t. a pose block as 7 columns whose first 6 hold the Jacobian
// w.r.t. the tangent perturbation (dp, dtheta) and whose 7th is zero; PlusJacobian is then
// [I_6; 0], so Ceres' product (factor Jacobian) * (PlusJacobian) is exactly the tangent
// Jacobian. This skips the 4x3 quaternion Jacobian on every evaluation. A factor that
// reports true ambient Jacobians (e.g. AutoDiffCostFunction) must not be used with this
// manifold.

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins {

class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  /// y [-] x = (p_y - p_x, Log(q_x^-1 q_y)).
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// Views of a pose block.
inline Eigen::Map<const Eigen::Vector3d> posePosition(const double* x) { return Eigen::Map<const Eigen::Vector3d>(x); }
inline Eigen::Map<const Eigen::Quaterniond> poseRotation(const double* x) {
  return Eigen::Map<const Eigen::Quaterniond>(x + 3);
}

/// Writes p, q into a pose block.
inline void setPose(double* x, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Map<Eigen::Vector3d>{x} = p;
  Eigen::Map<Eigen::Quaterniond>{x + 3} = q.normalized();
}

}  // namespace supervins

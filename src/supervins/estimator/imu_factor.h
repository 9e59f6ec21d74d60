#pragma once
// The IMU factor between consecutive window frames i and j: the pre-integrated measurement
// against the two states, whitened by the pre-integration covariance. Parameter blocks: pose_i
// (7), speed_bias_i (9: v, b_a, b_g), pose_j (7), speed_bias_j (9). Analytic Jacobians; pose
// columns follow PoseManifold's lifted convention.

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "supervins/imu/imu_preintegration.h"

namespace supervins {

class ImuFactor final : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  /// `preintegration` must outlive the factor; `gravity` is the world gravity vector (0, 0, -g).
  ImuFactor(const ImuPreintegration* preintegration, const Eigen::Vector3d& gravity)
      : pre_(preintegration), gravity_(gravity) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const ImuPreintegration* pre_;
  Eigen::Vector3d gravity_;
};

}  // namespace supervins

#pragma once
// A yaw angle as a Ceres 2.1 Manifold: one ambient and one tangent dimension, with the sum and
// difference wrapped into [-pi, pi) so that an angle never runs away across the branch cut.

#include <ceres/manifold.h>

#include "supervins/loop/four_dof.h"

namespace supervins::loop {

class AngleManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 1; }
  int TangentSize() const override { return 1; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    *x_plus_delta = normalizeAngle(*x + *delta);
    return true;
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    *jacobian = 1.0;
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    *y_minus_x = normalizeAngle(*y - *x);
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    *jacobian = 1.0;
    return true;
  }
};

}  // namespace supervins::loop

#include "supervins/features/stereo_epipolar_check.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "supervins/common/so3.h"

namespace supervins::features {

StereoEpipolarCheck::StereoEpipolarCheck(const Eigen::Isometry3d& T_left_right, double threshold_px,
                                         double virtual_focal_px)
    : threshold_px_(threshold_px), virtual_focal_px_(virtual_focal_px) {
  if (T_left_right.translation().norm() < 1e-9)
    throw std::invalid_argument("StereoEpipolarCheck: the two cameras have no baseline");
  // p_left = R p_right + t  =>  x_left^T [t]x R x_right = 0.
  essential_ = so3::skew(Eigen::Vector3d(T_left_right.translation())) * T_left_right.rotation();
}

double StereoEpipolarCheck::error(const Eigen::Vector2d& xy_left, const Eigen::Vector2d& xy_right) const {
  const Eigen::Vector3d l = xy_left.homogeneous();
  const Eigen::Vector3d r = xy_right.homogeneous();
  const Eigen::Vector3d line_in_left = essential_ * r;
  const Eigen::Vector3d line_in_right = essential_.transpose() * l;
  const double residual = std::abs(l.dot(line_in_left));
  const double norm_left = line_in_left.head<2>().norm();
  const double norm_right = line_in_right.head<2>().norm();
  if (norm_left < 1e-12 || norm_right < 1e-12) return std::numeric_limits<double>::infinity();
  return virtual_focal_px_ * std::max(residual / norm_left, residual / norm_right);
}

}  // namespace supervins::features

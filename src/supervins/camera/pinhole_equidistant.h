#pragma once
// Equidistant (Kannala-Brandt) fisheye model: theta_d = theta (1 + k1 theta^2 + k2 theta^4 +
// k3 theta^6 + k4 theta^8), with theta the angle from the optical axis. Kalibr calls it
// `pinhole-equi`, VINS-Fusion KANNALA_BRANDT, OpenCV cv::fisheye. It images rays beyond 90 deg.

#include <array>

#include "supervins/camera/camera_model.h"

namespace supervins::camera {

class PinholeEquidistant final : public CameraModel {
 public:
  PinholeEquidistant(int width, int height, const Eigen::Vector4d& intrinsics, const std::array<double, 4>& k1k2k3k4);

  std::string name() const override { return "pinhole-equidistant"; }
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv, Eigen::Matrix<double, 2, 3>* jacobian) const override;
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const override;

  const std::array<double, 4>& distortion() const { return k_; }

 private:
  /// theta_d(theta) and its derivative.
  double distortedAngle(double theta, double* derivative) const;

  std::array<double, 4> k_;
};

}  // namespace supervins::camera

#pragma once
// Pinhole camera with radial-tangential (Brown-Conrady, OpenCV k1 k2 p1 p2) distortion: the
// model of EuRoC's sensor.yaml, Kalibr's `pinhole-radtan` and VINS-Fusion's PINHOLE.

#include <array>

#include "supervins/camera/camera_model.h"

namespace supervins::camera {

class PinholeRadtan final : public CameraModel {
 public:
  PinholeRadtan(int width, int height, const Eigen::Vector4d& intrinsics, const std::array<double, 4>& k1k2p1p2);

  std::string name() const override { return "pinhole-radtan"; }
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv, Eigen::Matrix<double, 2, 3>* jacobian) const override;
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const override;

  /// Distortion on the normalised plane, with its 2x2 Jacobian.
  Eigen::Vector2d distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* jacobian = nullptr) const;
  /// Inverse of distort() by Gauss-Newton; exact to ~1e-12 inside the image.
  Eigen::Vector2d undistort(const Eigen::Vector2d& xy_distorted) const;

  const std::array<double, 4>& distortion() const { return d_; }

 private:
  std::array<double, 4> d_;
};

}  // namespace supervins::camera

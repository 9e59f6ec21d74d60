#include "supervins/camera/pinhole_radtan.h"

#include <Eigen/LU>

namespace supervins::camera {

PinholeRadtan::PinholeRadtan(int width, int height, const Eigen::Vector4d& intrinsics,
                             const std::array<double, 4>& k1k2p1p2)
    : CameraModel(width, height, intrinsics), d_(k1k2p1p2) {}

Eigen::Vector2d PinholeRadtan::distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* jacobian) const {
  const double x = xy.x();
  const double y = xy.y();
  const auto [k1, k2, p1, p2] = d_;
  const double x2 = x * x;
  const double y2 = y * y;
  const double xy_ = x * y;
  const double r2 = x2 + y2;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const Eigen::Vector2d out(x * radial + 2.0 * p1 * xy_ + p2 * (r2 + 2.0 * x2),
                            y * radial + p1 * (r2 + 2.0 * y2) + 2.0 * p2 * xy_);
  if (jacobian != nullptr) {
    const double d_radial_dr2 = k1 + 2.0 * k2 * r2;
    (*jacobian)(0, 0) = radial + 2.0 * x2 * d_radial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
    (*jacobian)(0, 1) = 2.0 * xy_ * d_radial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*jacobian)(1, 0) = 2.0 * xy_ * d_radial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*jacobian)(1, 1) = radial + 2.0 * y2 * d_radial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return out;
}

Eigen::Vector2d PinholeRadtan::undistort(const Eigen::Vector2d& xy_distorted) const {
  Eigen::Vector2d xy = xy_distorted;
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d residual = distort(xy, &J) - xy_distorted;
    if (residual.squaredNorm() < 1e-26) break;
    xy -= J.inverse() * residual;
  }
  return xy;
}

bool PinholeRadtan::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                            Eigen::Matrix<double, 2, 3>* jacobian) const {
  if (p_c.z() <= 1e-9) return false;
  const double inv_z = 1.0 / p_c.z();
  const Eigen::Vector2d xy(p_c.x() * inv_z, p_c.y() * inv_z);
  Eigen::Matrix2d J_distort;
  const Eigen::Vector2d xy_d = distort(xy, jacobian != nullptr ? &J_distort : nullptr);
  const auto& k = intrinsics_;
  uv = {k[0] * xy_d.x() + k[2], k[1] * xy_d.y() + k[3]};
  if (jacobian != nullptr) {
    Eigen::Matrix<double, 2, 3> J_normalize;
    J_normalize << inv_z, 0.0, -xy.x() * inv_z, 0.0, inv_z, -xy.y() * inv_z;
    *jacobian = Eigen::Vector2d(k[0], k[1]).asDiagonal() * J_distort * J_normalize;
  }
  return true;
}

Eigen::Vector3d PinholeRadtan::unproject(const Eigen::Vector2d& uv) const {
  const auto& k = intrinsics_;
  const Eigen::Vector2d xy = undistort({(uv.x() - k[2]) / k[0], (uv.y() - k[3]) / k[1]});
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

}  // namespace supervins::camera

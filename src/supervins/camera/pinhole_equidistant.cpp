#include "supervins/camera/pinhole_equidistant.h"

#include <cmath>

namespace supervins::camera {

namespace {
// Below this distance from the optical axis the model is the plain pinhole to first order.
constexpr double kAxisEpsilon = 1e-10;
}  // namespace

PinholeEquidistant::PinholeEquidistant(int width, int height, const Eigen::Vector4d& intrinsics,
                                       const std::array<double, 4>& k1k2k3k4)
    : CameraModel(width, height, intrinsics), k_(k1k2k3k4) {}

double PinholeEquidistant::distortedAngle(double theta, double* derivative) const {
  const double t2 = theta * theta;
  const auto [k1, k2, k3, k4] = k_;
  const double poly = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
  if (derivative != nullptr) *derivative = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
  return theta * poly;
}

bool PinholeEquidistant::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                                 Eigen::Matrix<double, 2, 3>* jacobian) const {
  const double X = p_c.x();
  const double Y = p_c.y();
  const double Z = p_c.z();
  const double r = std::hypot(X, Y);
  const auto& k = intrinsics_;
  if (r < kAxisEpsilon) {
    if (Z <= 0.0) return false;
    uv = {k[0] * X / Z + k[2], k[1] * Y / Z + k[3]};
    if (jacobian != nullptr) *jacobian << k[0] / Z, 0.0, -k[0] * X / (Z * Z), 0.0, k[1] / Z, -k[1] * Y / (Z * Z);
    return true;
  }
  const double theta = std::atan2(r, Z);
  double dtheta_d = 0.0;
  const double theta_d = distortedAngle(theta, &dtheta_d);
  const double m = theta_d / r;  // pixels per unit of X (before the focal length)
  uv = {k[0] * m * X + k[2], k[1] * m * Y + k[3]};
  if (jacobian != nullptr) {
    const double rho2 = r * r + Z * Z;
    const double dtheta_dr = Z / rho2;
    const double dtheta_dZ = -r / rho2;
    // m(r, theta(r, Z)): dm/dr = (theta_d' dtheta/dr r - theta_d) / r^2.
    const double dm_dr = (dtheta_d * dtheta_dr * r - theta_d) / (r * r);
    const double dm_dX = dm_dr * X / r;
    const double dm_dY = dm_dr * Y / r;
    const double dm_dZ = dtheta_d * dtheta_dZ / r;
    *jacobian << k[0] * (m + X * dm_dX), k[0] * X * dm_dY, k[0] * X * dm_dZ, k[1] * Y * dm_dX, k[1] * (m + Y * dm_dY),
        k[1] * Y * dm_dZ;
  }
  return true;
}

Eigen::Vector3d PinholeEquidistant::unproject(const Eigen::Vector2d& uv) const {
  const auto& k = intrinsics_;
  const double mx = (uv.x() - k[2]) / k[0];
  const double my = (uv.y() - k[3]) / k[1];
  const double theta_d = std::hypot(mx, my);
  if (theta_d < kAxisEpsilon) return Eigen::Vector3d(mx, my, 1.0).normalized();
  // Newton on theta_d(theta) = theta_d, from theta = theta_d.
  double theta = theta_d;
  for (int iteration = 0; iteration < 20; ++iteration) {
    double derivative = 0.0;
    const double residual = distortedAngle(theta, &derivative) - theta_d;
    if (std::abs(residual) < 1e-14) break;
    theta -= residual / derivative;
  }
  const double s = std::sin(theta) / theta_d;
  return Eigen::Vector3d(mx * s, my * s, std::cos(theta));
}

}  // namespace supervins::camera

#pragma once
// Trajectory comparisons for the estimator tests, derived independently of the estimator: the
// best yaw + translation (4-DoF, the unobservable directions of visual-inertial odometry) or
// similarity (with scale, for checking a monocular scale) between estimate and truth, and the
// RMS position error after it.

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins::test {

struct Alignment {
  double yaw = 0.0;
  double scale = 1.0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double rmse = 0.0;  ///< RMS of |truth - (s R est + t)|
};

/// Least squares over yaw (rotation about z), translation and, with `with_scale`, a scale:
/// truth_i ~ s Rz(yaw) est_i + t. Closed form: centre both sets; yaw = atan2 of the xy
/// cross-covariance; s = <Rz est_c, truth_c> / |est_c|^2.
inline Alignment alignYawTranslation(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& truth,
                                     bool with_scale = false) {
  Alignment a;
  const std::size_t n = est.size();
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mt = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    me += est[i];
    mt += truth[i];
  }
  me /= static_cast<double>(n);
  mt /= static_cast<double>(n);
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d e = est[i] - me, t = truth[i] - mt;
    sxx += e.x() * t.x() + e.y() * t.y();
    sxy += e.x() * t.y() - e.y() * t.x();
  }
  a.yaw = std::atan2(sxy, sxx);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(a.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (with_scale) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d e = R * (est[i] - me);
      num += e.dot(truth[i] - mt);
      den += e.squaredNorm();
    }
    a.scale = num / den;
  }
  a.translation = mt - a.scale * R * me;
  double sq = 0;
  for (std::size_t i = 0; i < n; ++i) sq += (truth[i] - (a.scale * R * est[i] + a.translation)).squaredNorm();
  a.rmse = std::sqrt(sq / static_cast<double>(n));
  return a;
}

}  // namespace supervins::test

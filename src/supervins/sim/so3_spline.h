#pragma once
// A uniform cumulative cubic B-spline on SO(3) (Kim et al. 1995; derivatives as in Sommer et
// al., "Efficient derivative computation for cumulative B-splines on Lie groups", CVPR 2020):
//   R(t) = C_i * prod_{j=1..3} Exp(B~_j(u) * Log(C_{i+j-1}^-1 C_{i+j})).
// R is C^2, so the body angular rate (what the gyroscope sees) is exact and C^1.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/common/so3.h"

namespace supervins::sim {

class So3Spline {
 public:
  static constexpr int kOrder = 4;

  /// Segment i covers [t0 + i dt, t0 + (i + 1) dt) and uses control rotations i .. i + 3.
  So3Spline(double t0, double dt, std::vector<Eigen::Quaterniond> control);

  /// Nonlinear least-squares fit (Ceres, quaternion manifold) of the spline to orientation
  /// samples: minimises sum |Log(R_k^-1 R(t_k))|^2. Times in seconds, increasing.
  static So3Spline fit(const std::vector<double>& times, const std::vector<Eigen::Quaterniond>& orientations,
                       double knot_spacing);

  double startTime() const { return t0_; }
  double endTime() const { return t0_ + static_cast<double>(control_.size() - kOrder + 1) * dt_; }
  const std::vector<Eigen::Quaterniond>& controlRotations() const { return control_; }

  /// R_world_body(t). Times outside the range are clamped.
  Eigen::Quaterniond orientation(double t) const;
  /// omega_body with dR/dt = R [omega]x, in rad/s.
  Eigen::Vector3d angularVelocity(double t) const;
  /// d(omega_body)/dt in rad/s^2.
  Eigen::Vector3d angularAcceleration(double t) const;

  /// The spline's value on one segment from its four control rotations and the cumulative
  /// weights B~_1..3(u); templated so that the fit can differentiate it automatically.
  template <typename T>
  static Eigen::Quaternion<T> evaluateSegment(const Eigen::Quaternion<T>& c0, const Eigen::Quaternion<T>& c1,
                                              const Eigen::Quaternion<T>& c2, const Eigen::Quaternion<T>& c3,
                                              const Eigen::Vector3d& cumulative_weights) {
    const Eigen::Quaternion<T>* c[4] = {&c0, &c1, &c2, &c3};
    Eigen::Quaternion<T> q = c0;
    for (int j = 1; j < kOrder; ++j) {
      const Eigen::Matrix<T, 3, 1> d = so3::log(Eigen::Quaternion<T>(c[j - 1]->conjugate() * *c[j]));
      q = q * so3::exp(Eigen::Matrix<T, 3, 1>(d * T(cumulative_weights[j - 1])));
    }
    return q;
  }

 private:
  struct Derivatives {
    Eigen::Quaterniond q;
    Eigen::Vector3d omega;
    Eigen::Vector3d omega_dot;
  };
  Derivatives evaluate(double t) const;

  double t0_;
  double dt_;
  std::vector<Eigen::Quaterniond> control_;
};

}  // namespace supervins::sim

// The motion splines: the B-spline bases, exact derivatives (against finite differences of the
// values), and fits that follow the data they were fitted to.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "supervins/common/so3.h"
#include "supervins/sim/position_spline.h"
#include "supervins/sim/so3_spline.h"
#include "supervins/sim/uniform_bspline.h"

namespace supervins::sim {
namespace {

TEST(UniformBSpline, CubicMatrixIsTheTextbookOne) {
  // The uniform cubic B-spline: (1/6) [1 4 1 0; -3 0 3 0; 3 -6 3 0; -1 3 -3 1] (rows: powers).
  Eigen::Matrix4d expected;
  expected << 1, 4, 1, 0, -3, 0, 3, 0, 3, -6, 3, 0, -1, 3, -3, 1;
  expected /= 6.0;
  EXPECT_LT((uniformBlendingMatrix<4>() - expected).norm(), 1e-14);
}

TEST(UniformBSpline, QuinticBasisIsAPartitionOfUnityAndNonNegative) {
  const Eigen::Matrix<double, 6, 6> M = uniformBlendingMatrix<6>();
  for (double u = 0.0; u <= 1.0; u += 0.05) {
    const Eigen::Matrix<double, 6, 1> b = M.transpose() * powerVector<6>(u, 0);
    EXPECT_NEAR(b.sum(), 1.0, 1e-14) << "u = " << u;
    EXPECT_GE(b.minCoeff(), -1e-15) << "u = " << u;
    // Derivatives of a partition of unity sum to zero.
    EXPECT_NEAR((M.transpose() * powerVector<6>(u, 1)).sum(), 0.0, 1e-13);
  }
  // C^4 across the segment boundary: the basis of control j at u = 1 equals that of j + 1 at
  // u = 0, for the value and every derivative up to the fourth.
  for (int d = 0; d <= 4; ++d) {
    const Eigen::Matrix<double, 6, 1> end = M.transpose() * powerVector<6>(1.0, d);
    const Eigen::Matrix<double, 6, 1> start = M.transpose() * powerVector<6>(0.0, d);
    for (int j = 0; j + 1 < 6; ++j) EXPECT_NEAR(end[j + 1], start[j], 1e-12) << "derivative " << d << " j " << j;
  }
}

TEST(PositionSpline, DerivativesMatchFiniteDifferences) {
  std::vector<Eigen::Vector3d> control;
  for (int j = 0; j < 20; ++j) control.emplace_back(std::sin(0.7 * j), std::cos(0.3 * j) * j * 0.1, 0.05 * j * j);
  const PositionSpline spline(2.0, 0.1, control);
  const double h = 1e-5;
  for (double t = 2.01; t < spline.endTime() - 0.01; t += 0.037) {
    for (int d = 1; d <= 4; ++d) {
      const Eigen::Vector3d numeric = (spline.evaluate(t + h, d - 1) - spline.evaluate(t - h, d - 1)) / (2.0 * h);
      const Eigen::Vector3d analytic = spline.evaluate(t, d);
      // Central differences err by h^2/6 |x'''| ~ 1e-10 relative; the 1e-5 absolute + 1e-6
      // relative bound leaves room for the rounding of (x(t+h) - x(t-h)) / 2h ~ 1e-16 / 1e-5.
      EXPECT_LT((numeric - analytic).norm(), 1e-5 + 1e-6 * analytic.norm()) << "t " << t << " derivative " << d;
    }
  }
}

TEST(PositionSpline, FitFollowsSmoothData) {
  // A smooth path sampled at 200 Hz: a quintic spline with 0.1 s knots represents sinusoids
  // of a few seconds' period to within micrometres (the interpolation error of a degree-5
  // spline scales as (knot spacing x angular frequency)^6).
  std::vector<double> times;
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k <= 2000; ++k) {
    const double t = k * 0.005;
    times.push_back(t);
    points.emplace_back(std::sin(t), 0.5 * std::cos(1.3 * t), 0.2 * t);
  }
  const PositionSpline spline = PositionSpline::fit(times, points, 0.1);
  double worst = 0.0, worst_velocity = 0.0;
  for (double t = 0.2; t < 9.8; t += 0.0123) {
    worst =
        std::max(worst, (spline.evaluate(t) - Eigen::Vector3d(std::sin(t), 0.5 * std::cos(1.3 * t), 0.2 * t)).norm());
    const Eigen::Vector3d v(std::cos(t), -0.65 * std::sin(1.3 * t), 0.2);
    worst_velocity = std::max(worst_velocity, (spline.evaluate(t, 1) - v).norm());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_velocity, 1e-5);
}

Eigen::Quaterniond smoothRotation(double t) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * std::sin(0.9 * t), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(0.3 * std::cos(1.7 * t), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(0.2 * t, Eigen::Vector3d::UnitX()));
}

TEST(So3Spline, AngularVelocityAndAccelerationMatchFiniteDifferences) {
  std::vector<Eigen::Quaterniond> control;
  for (int j = 0; j < 16; ++j) control.push_back(smoothRotation(0.25 * j));
  const So3Spline spline(0.0, 0.1, control);
  const double h = 1e-5;
  for (double t = 0.01; t < spline.endTime() - 0.01; t += 0.029) {
    // dR/dt = R [omega]x, so omega ~ Log(R(t-h)^T R(t+h)) / 2h.
    const Eigen::Vector3d numeric =
        so3::log(Eigen::Quaterniond(spline.orientation(t - h).conjugate() * spline.orientation(t + h))) / (2.0 * h);
    const Eigen::Vector3d omega = spline.angularVelocity(t);
    EXPECT_LT((numeric - omega).norm(), 1e-6 + 1e-6 * omega.norm()) << "t " << t;
    const Eigen::Vector3d numeric_dot = (spline.angularVelocity(t + h) - spline.angularVelocity(t - h)) / (2.0 * h);
    EXPECT_LT((numeric_dot - spline.angularAcceleration(t)).norm(), 1e-4 + 1e-5 * numeric_dot.norm()) << "t " << t;
  }
}

TEST(So3Spline, FitFollowsSmoothRotations) {
  std::vector<double> times;
  std::vector<Eigen::Quaterniond> samples;
  for (int k = 0; k <= 1000; ++k) {
    times.push_back(k * 0.005);
    samples.push_back(smoothRotation(k * 0.005));
  }
  const So3Spline spline = So3Spline::fit(times, samples, 0.1);
  double worst = 0.0;
  for (double t = 0.2; t < 4.8; t += 0.011)
    worst = std::max(worst, so3::angleBetween(spline.orientation(t), smoothRotation(t)));
  // A cubic spline with 0.1 s knots on rotations of ~1 rad/s: error ~ (dt omega)^4 / 384 ~ 1e-6.
  EXPECT_LT(worst, 2e-5);
}

}  // namespace
}  // namespace supervins::sim

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "supervins/camera/camera_factory.h"
#include "supervins/camera/pinhole_equidistant.h"
#include "supervins/camera/pinhole_radtan.h"
#include "support/check_list.h"

namespace supervins::camera {
namespace {

// EuRoC cam0 and a TUM-VI-like fisheye.
PinholeRadtan eurocCam0() {
  return PinholeRadtan(752, 480, {458.654, 457.296, 367.215, 248.375},
                       {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}
PinholeEquidistant fisheye() {
  return PinholeEquidistant(512, 512, {190.978, 190.973, 254.932, 256.897},
                            {0.0034823, 0.000715, -0.0020532, 0.0002029});
}

// Over 2000 random points within max_angle_rad of the axis that land in the image: pixel -> ray
// -> pixel round trips, the ray is the point's direction, and the analytic Jacobian matches
// central differences. A failure names the worst case of each check.
template <typename Model>
::testing::AssertionResult roundTripAndJacobianHold(const Model& model, double max_angle_rad) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-max_angle_rad, max_angle_rad);
  std::uniform_real_distribution<double> depth(0.5, 20.0);
  test::CheckList checks;
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const double ax = angle(rng);
    const double ay = angle(rng);
    const Eigen::Vector3d p = Eigen::Vector3d(std::tan(ax), std::tan(ay), 1.0).normalized() * depth(rng);
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    if (!model.project(p, uv, &J)) return ::testing::AssertionFailure() << "point " << i << " did not project";
    if (!model.isInImage(uv)) continue;
    ++checked;
    const std::string where = "point " + std::to_string(i);
    // Round trip: pixel -> ray -> pixel, and the ray is the point's direction.
    const Eigen::Vector3d ray = model.unproject(uv);
    checks.expectLess((ray - p.normalized()).norm(), 1e-9, where + " ray error");
    Eigen::Vector2d uv2;
    if (!model.project(ray * 3.0, uv2, nullptr))
      return ::testing::AssertionFailure() << where << ": its ray did not project";
    checks.expectLess((uv2 - uv).norm(), 1e-7, where + " round-trip pixel error");
    // Analytic Jacobian against central differences.
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(p[k]));
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp[k] = h;
      Eigen::Vector2d plus;
      Eigen::Vector2d minus;
      model.project(p + dp, plus, nullptr);
      model.project(p - dp, minus, nullptr);
      const Eigen::Vector2d numeric = (plus - minus) / (2 * h);
      checks.expectLess((numeric - J.col(k)).norm(), 1e-4 * std::max(1.0, J.col(k).norm()),
                        where + " Jacobian column " + std::to_string(k) + " error");
    }
  }
  checks.expectLess(500, checked, "points in the image");
  return checks.result();
}

TEST(PinholeRadtan, RoundTripAndJacobian) {
  EXPECT_TRUE(roundTripAndJacobianHold(eurocCam0(), 0.6));
}

TEST(PinholeEquidistant, RoundTripAndJacobian) {
  EXPECT_TRUE(roundTripAndJacobianHold(fisheye(), 1.2));
}

TEST(PinholeEquidistant, ImagesRaysBeyondNinetyDegrees) {
  const auto model = fisheye();
  Eigen::Vector2d uv;
  ASSERT_TRUE(model.project(Eigen::Vector3d(1.0, 0.2, -0.1), uv, nullptr));
  EXPECT_LT((model.unproject(uv) - Eigen::Vector3d(1.0, 0.2, -0.1).normalized()).norm(), 1e-9);
}

TEST(PinholeRadtan, MatchesTheDistortionFormula) {
  // One hand-checked point: x = 0.2, y = -0.1 on the normalised plane.
  const auto model = eurocCam0();
  const double x = 0.2;
  const double y = -0.1;
  const double r2 = x * x + y * y;
  const auto& d = model.distortion();
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  Eigen::Vector2d uv;
  ASSERT_TRUE(model.project({x * 2, y * 2, 2}, uv, nullptr));
  EXPECT_NEAR(uv.x(), 458.654 * xd + 367.215, 1e-9);
  EXPECT_NEAR(uv.y(), 457.296 * yd + 248.375, 1e-9);
  EXPECT_LT((model.undistort(model.distort({x, y})) - Eigen::Vector2d(x, y)).norm(), 1e-12);
}

TEST(PinholeRadtan, RejectsPointsBehind) {
  Eigen::Vector2d uv;
  EXPECT_FALSE(eurocCam0().project({0.1, 0.1, -1.0}, uv, nullptr));
}

TEST(CameraFactory, BuildsFromCalibration) {
  CameraCalibration c;
  c.width = 752;
  c.height = 480;
  c.intrinsics = {458.654, 457.296, 367.215, 248.375};
  c.distortion = {-0.28, 0.07, 0.0002, 0.00002};
  EXPECT_EQ(makeCameraModel(c)->name(), "pinhole-radtan");
  c.distortion_model = "equidistant";
  EXPECT_EQ(makeCameraModel(c)->name(), "pinhole-equidistant");
  c.distortion_model = "mei";
  EXPECT_THROW(makeCameraModel(c), std::runtime_error);
  c.distortion_model = "equidistant";
  c.distortion = {0.1};
  EXPECT_THROW(makeCameraModel(c), std::runtime_error);
}

}  // namespace
}  // namespace supervins::camera

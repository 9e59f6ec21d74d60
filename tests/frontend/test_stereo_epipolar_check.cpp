#include <gtest/gtest.h>

#include <random>

#include "supervins/common/so3.h"
#include "supervins/features/stereo_epipolar_check.h"

namespace supervins::features {
namespace {

// An EuRoC-like rig: right camera 11 cm to the right, slightly rotated.
Eigen::Isometry3d rightInLeft() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3::exp(Eigen::Vector3d(0.003, -0.002, 0.001)).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.11, 0.001, -0.0005);
  return T;
}

TEST(StereoEpipolarCheck, TrueMatchesPassAndVerticalOffsetsAreMeasured) {
  const Eigen::Isometry3d T_l_r = rightInLeft();
  const StereoEpipolarCheck check(T_l_r, 2.0, 460.0);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> lateral(-0.5, 0.5);
  std::uniform_real_distribution<double> depth(0.5, 30.0);
  for (int i = 0; i < 200; ++i) {
    const double z = depth(rng);
    const Eigen::Vector3d p_l(lateral(rng) * z, lateral(rng) * z * 0.6, z);
    const Eigen::Vector3d p_r = T_l_r.inverse() * p_l;
    const Eigen::Vector2d xl = p_l.head<2>() / p_l.z();
    const Eigen::Vector2d xr = p_r.head<2>() / p_r.z();
    EXPECT_LT(check.error(xl, xr), 1e-6);
    EXPECT_TRUE(check.accepts(xl, xr));
    // The epipolar lines of a near-horizontal rig are near-horizontal, so a vertical offset of
    // 5 virtual px is measured as about 5 px (within the lines' tilt, far below 1 px here).
    const Eigen::Vector2d moved = xr + Eigen::Vector2d(0.0, 5.0 / 460.0);
    EXPECT_NEAR(check.error(xl, moved), 5.0, 0.5);
    EXPECT_FALSE(check.accepts(xl, moved));
  }
}

TEST(StereoEpipolarCheck, NoBaselineIsRejected) {
  EXPECT_THROW(StereoEpipolarCheck(Eigen::Isometry3d::Identity(), 1.0, 460.0), std::invalid_argument);
}

}  // namespace
}  // namespace supervins::features

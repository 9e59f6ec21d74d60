#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "supervins/common/so3.h"
#include "supervins/features/fundamental_ransac.h"

namespace supervins::features {
namespace {

constexpr double kFocal = 460.0;  // the virtual focal length the threshold is measured in

// Distance [virtual px] of b from the epipolar line of a under the true essential matrix,
// the larger of the two directions (the measure OpenCV's RANSAC thresholds).
double trueEpipolarDistance(const Eigen::Matrix3d& E, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector3d ha = a.homogeneous();
  const Eigen::Vector3d hb = b.homogeneous();
  const Eigen::Vector3d line_b = E * ha;
  const Eigen::Vector3d line_a = E.transpose() * hb;
  const double r = std::abs(hb.dot(line_b));
  return kFocal * std::max(r / line_b.head<2>().norm(), r / line_a.head<2>().norm());
}

TEST(FundamentalRansac, RemovesPointsOffTheEpipolarGeometryAndKeepsTheRest) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lateral(-3.0, 3.0);
  std::uniform_real_distribution<double> depth(2.0, 12.0);  // a deep scene: not degenerate
  std::normal_distribution<double> pixel_noise(0.0, 0.2 / kFocal);
  std::uniform_real_distribution<double> outlier_shift(5.0 / kFocal, 30.0 / kFocal);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  // Camera b relative to a: p_b = R p_a + t.
  const Eigen::Matrix3d R = so3::exp(Eigen::Vector3d(0.02, -0.03, 0.01)).toRotationMatrix();
  const Eigen::Vector3d t(0.3, 0.05, 0.1);
  const Eigen::Matrix3d E = so3::skew(t) * R;  // x_b^T E x_a = 0

  std::vector<Eigen::Vector2d> a;
  std::vector<Eigen::Vector2d> b;
  std::vector<bool> corrupted;
  while (a.size() < 200) {
    const double z = depth(rng);
    const Eigen::Vector3d p_a(lateral(rng) * z / 6.0, lateral(rng) * z / 9.0, z);
    const Eigen::Vector3d p_b = R * p_a + t;
    if (p_b.z() <= 0.5) continue;
    a.push_back(p_a.head<2>() / p_a.z() + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)));
    Eigen::Vector2d xb = p_b.head<2>() / p_b.z() + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng));
    const bool corrupt = unit(rng) < 0.2;
    if (corrupt) {
      const double phi = angle(rng);
      xb += outlier_shift(rng) * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    }
    b.push_back(xb);
    corrupted.push_back(corrupt);
  }

  FundamentalRansac ransac(FundamentalRansacOptions{1.0, kFocal, 0.99});
  std::vector<std::uint8_t> inliers;
  ransac.reject(a, b, cv::Size(752, 480), inliers);
  ASSERT_EQ(inliers.size(), a.size());

  int clean = 0;
  int clean_kept = 0;
  int far_outliers = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = trueEpipolarDistance(E, a[i], b[i]);
    if (!corrupted[i]) {
      ++clean;
      clean_kept += inliers[i];
    } else if (d > 3.0) {
      // 3x the threshold: even a model fitted to noisy samples is not that far off.
      ++far_outliers;
      EXPECT_EQ(inliers[i], 0) << "outlier " << i << " at " << d << " px from its epipolar line was kept";
    }
  }
  ASSERT_GT(far_outliers, 10);  // the test exercises rejection
  // With 0.2 px noise a clean pair is within 1 px of the true model almost surely (5 sigma);
  // the RANSAC model is fitted to noisy points, so allow a few at the edge to fall out.
  EXPECT_GE(clean_kept, 0.9 * clean) << clean_kept << " of " << clean << " clean pairs kept";
}

TEST(FundamentalRansac, TooFewPointsAreAllKept) {
  FundamentalRansac ransac;
  std::vector<Eigen::Vector2d> a(5, Eigen::Vector2d(0.1, 0.2));
  std::vector<Eigen::Vector2d> b(5, Eigen::Vector2d(0.3, 0.2));
  std::vector<std::uint8_t> inliers;
  ransac.reject(a, b, cv::Size(100, 100), inliers);
  EXPECT_EQ(inliers, std::vector<std::uint8_t>(5, 1));
}

TEST(FundamentalRansac, MismatchedListsThrow) {
  FundamentalRansac ransac;
  std::vector<std::uint8_t> inliers;
  EXPECT_THROW(ransac.reject({Eigen::Vector2d::Zero()}, {}, cv::Size(10, 10), inliers), std::invalid_argument);
}

}  // namespace
}  // namespace supervins::features

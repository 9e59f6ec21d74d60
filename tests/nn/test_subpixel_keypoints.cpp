// Sub-pixel keypoints (issue 15, SuperPointConfig::subpixel): the quadratic fit on synthetic score
// maps with a known sub-pixel peak, and the corner refinement with the shipped weights on a
// rendered checkerboard whose X-junctions lie at known sub-pixel positions. Each test also checks
// that the integer path misses the same target, so that it fails without the refinement.

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "supervins/nn/superpoint.h"
#include "support/test_support.h"

namespace supervins::nn {
namespace {

constexpr int kW = 40, kH = 32;

// A Gaussian blob of width sigma (the shipped detector's peaks are ~1-1.5 px wide) at (x0, y0).
std::vector<float> gaussianMap(double x0, double y0, double sigma) {
  std::vector<float> map(static_cast<std::size_t>(kW) * kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      map[static_cast<std::size_t>(y) * kW + x] =
          static_cast<float>(std::exp(-((x - x0) * (x - x0) + (y - y0) * (y - y0)) / (2 * sigma * sigma)));
  return map;
}

TEST(SubpixelKeypoints, QuadraticFitFindsTheSubpixelPeakOfAScoreMap) {
  for (const double sigma : {1.0, 1.5}) {
    for (const auto& [x0, y0] : {std::pair{20.42, 15.63}, std::pair{11.6, 20.35}, std::pair{27.3, 9.55}}) {
      const auto map = gaussianMap(x0, y0, sigma);
      const int xi = static_cast<int>(std::lround(x0)), yi = static_cast<int>(std::lround(y0));
      ASSERT_GT(std::hypot(xi - x0, yi - y0), 0.4) << "the integer peak must miss the target";
      for (const int radius : {1, 2}) {
        const Eigen::Vector2d o = quadraticPeakOffset(map.data(), kH, kW, xi, yi, radius);
        EXPECT_LE(std::hypot(xi + o.x() - x0, yi + o.y() - y0), 0.2)
            << "sigma " << sigma << ", window " << 2 * radius + 1 << ", peak (" << x0 << ", " << y0 << ")";
      }
    }
  }
}

TEST(SubpixelKeypoints, QuadraticFitIsExactOnAQuadraticAndClampedToTheWindow) {
  // An elongated, tilted paraboloid: the least-squares fit reproduces it, so the offset is exact.
  const double x0 = 20.37, y0 = 15.81;
  std::vector<float> map(static_cast<std::size_t>(kW) * kH);
  auto paraboloid = [&](double dx, double dy) { return 5.0 - 0.3 * dx * dx - 0.5 * dy * dy + 0.2 * dx * dy; };
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      map[static_cast<std::size_t>(y) * kW + x] = static_cast<float>(paraboloid(x - x0, y - y0));
  const Eigen::Vector2d o = quadraticPeakOffset(map.data(), kH, kW, 20, 16, 2);
  EXPECT_NEAR(20 + o.x(), x0, 1e-4);
  EXPECT_NEAR(16 + o.y(), y0, 1e-4);
  // Its maximum 3.7 px away, asked from (20, 16): the offset stops at the window's edge.
  const Eigen::Vector2d far = quadraticPeakOffset(map.data(), kH, kW, 24, 16, 1);
  EXPECT_DOUBLE_EQ(far.x(), -1.0);
  // A saddle has no maximum: the peak stays.
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      map[static_cast<std::size_t>(y) * kW + x] = static_cast<float>((x - x0) * (x - x0) - (y - y0) * (y - y0));
  EXPECT_EQ(quadraticPeakOffset(map.data(), kH, kW, 20, 16, 1), Eigen::Vector2d::Zero());
}

// A 4x4 checkerboard of 20 px cells rotated by 20 degrees about a sub-pixel centre, anti-aliased by
// 8x8 supersampling (pixel centres at integers); its nine inner X-junctions are returned.
cv::Mat renderCheckerboard(std::vector<Eigen::Vector2d>& junctions) {
  const int width = 160, height = 128, ss = 8;
  const Eigen::Vector2d centre(80.37, 63.71);
  const double angle = 20.0 * M_PI / 180.0, cell = 20.0;
  Eigen::Matrix2d R;
  R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  cv::Mat image(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const Eigen::Vector2d p(x - 0.5 + (i + 0.5) / ss, y - 0.5 + (j + 0.5) / ss);
          const Eigen::Vector2d u = R.transpose() * (p - centre) / cell;
          if (std::abs(u.x()) >= 2 || std::abs(u.y()) >= 2) {
            sum += 128;
          } else {
            sum += ((static_cast<int>(std::floor(u.x())) + static_cast<int>(std::floor(u.y()))) & 1) ? 210 : 40;
          }
        }
      image.at<unsigned char>(y, x) = static_cast<unsigned char>(std::lround(sum / (ss * ss)));
    }
  junctions.clear();
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) junctions.push_back(centre + R * Eigen::Vector2d(i * cell, j * cell));
  return image;
}

// Distance of the keypoint nearest to each junction, for junctions with a keypoint within 3 px.
std::vector<double> junctionErrors(const Features& f, const std::vector<Eigen::Vector2d>& junctions) {
  std::vector<double> errors;
  for (const auto& c : junctions) {
    double best = 1e9;
    for (const auto& k : f.keypoints) best = std::min(best, (k.cast<double>() - c).norm());
    if (best <= 3.0) errors.push_back(best);
  }
  return errors;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 1e9 : v[v.size() / 2];
}

TEST(SubpixelKeypoints, CornerRefinementPutsTheShippedDetectorOnRenderedCornersWithin02Px) {
  const auto weights = test::sourceDir() / "models" / "superpoint_supervins.safetensors";
  std::vector<Eigen::Vector2d> junctions;
  const cv::Mat image = renderCheckerboard(junctions);

  SuperPointConfig config = SuperPointConfig::fromWeights(weights);
  SuperPoint integer(weights, config);
  const std::vector<double> before = junctionErrors(integer.detectAndDescribe(image), junctions);

  config.subpixel = SubpixelRefinement::kCorner;
  config.subpixel_window = 9;
  SuperPoint refined(weights, config);
  const std::vector<double> after = junctionErrors(refined.detectAndDescribe(image), junctions);

  ASSERT_GE(before.size(), 7u) << "the detector should find most of the nine junctions";
  ASSERT_GE(after.size(), before.size());
  EXPECT_GT(median(before), 0.5) << "integer keypoints cannot sit on these sub-pixel junctions";
  for (std::size_t i = 0; i < after.size(); ++i) EXPECT_LE(after[i], 0.2) << "junction " << i;
}

TEST(SubpixelKeypoints, BadWindowIsRejected) {
  const auto weights = test::sourceDir() / "models" / "superpoint_supervins.safetensors";
  SuperPointConfig config = SuperPointConfig::fromWeights(weights);
  config.subpixel = SubpixelRefinement::kQuadratic;
  config.subpixel_window = 4;
  EXPECT_THROW(SuperPoint(weights, config), std::invalid_argument);
  EXPECT_THROW(parseSubpixelRefinement("softargmax"), std::invalid_argument);
  EXPECT_EQ(parseSubpixelRefinement(subpixelRefinementName(SubpixelRefinement::kCorner)), SubpixelRefinement::kCorner);
}

TEST(SubpixelKeypoints, DetectorSettingsComeFromTheWeightsMetadata) {
  const auto config = SuperPointConfig::fromWeights(test::sourceDir() / "models" / "superpoint_supervins.safetensors");
  EXPECT_FLOAT_EQ(config.keypoint_threshold, 0.005f);  // models/MODEL_CARD.md, config/models.yaml
  EXPECT_EQ(config.nms_radius, 4);
}

}  // namespace
}  // namespace supervins::nn

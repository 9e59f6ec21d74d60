#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "supervins/features/anchor_patch_refiner.h"
#include "synthetic_images.h"

namespace supervins::features {
namespace {

// The texture warped by an affine map about (cx, cy): rotation `deg`, zoom `s`, then the point
// (cx, cy) moved by (dx, dy); grey values times `gain` plus `offset` (an exposure change).
cv::Mat affineView(const cv::Mat& texture, double cx, double cy, double deg, double s, double dx, double dy,
                   double gain, double offset) {
  const double a = deg * M_PI / 180.0;
  const double c = s * std::cos(a);
  const double n = s * std::sin(a);
  const cv::Matx23d A(c, -n, cx + dx - (c * cx - n * cy), n, c, cy + dy - (n * cx + c * cy));
  cv::Mat warped;
  cv::warpAffine(texture, warped, cv::Mat(A), texture.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT_101);
  cv::Mat out;
  warped.convertTo(out, CV_8UC1, gain, offset);
  return out;
}

TEST(AnchorPatchRefiner, FindsTheAnchorPointUnderAnAffineWarpAndAnExposureChange) {
  const cv::Mat texture = test::makeTexture(320, 240, 7);
  AnchorPatchRefiner refiner;
  int refined = 0;
  for (int k = 0; k < 12; ++k) {
    const cv::Point2f anchor_point(100.0f + 11.3f * static_cast<float>(k), 80.0f + 7.7f * static_cast<float>(k));
    AnchorPatch anchor;
    refiner.makeAnchor(texture, anchor_point, anchor);
    ASSERT_TRUE(anchor.usable);
    ASSERT_EQ(anchor.values.size(), 21U * 21U);
    // 8 deg and 8 % zoom about the point, which moves by (3.37, -1.61) px; 30 % darker.
    const cv::Mat view = affineView(texture, anchor_point.x, anchor_point.y, 8.0, 1.08, 3.37, -1.61, 0.7, 10.0);
    const cv::Point2f truth = anchor_point + cv::Point2f(3.37f, -1.61f);
    // KLT's position, off by a pixel (what a drifted track looks like).
    cv::Point2f p = truth + cv::Point2f(0.8f, -0.6f);
    double rho = 0.0;
    ASSERT_EQ(refiner.refine(anchor, view, p, &rho), AnchorOutcome::kRefined) << "point " << k;
    EXPECT_GT(rho, 0.95);
    EXPECT_LT(std::hypot(p.x - truth.x, p.y - truth.y), 0.1) << "point " << k;
    ++refined;
  }
  EXPECT_EQ(refined, 12);
}

TEST(AnchorPatchRefiner, DropsAPatchThatNoLongerLooksLikeItsAnchorAndDistrustsLargeMoves) {
  const cv::Mat texture = test::makeTexture(320, 240, 8);
  const cv::Mat other = test::makeTexture(320, 240, 9);
  AnchorPatchRefiner refiner;
  AnchorPatch anchor;
  refiner.makeAnchor(texture, cv::Point2f(160.0f, 120.0f), anchor);
  cv::Point2f p(160.0f, 120.0f);
  double rho = 1.0;
  const AnchorOutcome outcome = refiner.refine(anchor, other, p, &rho);
  EXPECT_NE(outcome, AnchorOutcome::kRefined) << "correlation " << rho;
  EXPECT_EQ(p, cv::Point2f(160.0f, 120.0f)) << "a refused refinement must not move the point";

  // The same texture 3 px away from KLT's position: the patch is found, but farther than the
  // 2 px the refinement may move a point, so KLT's position is kept and a new anchor asked for.
  const cv::Mat moved = affineView(texture, 160.0, 120.0, 0.0, 1.0, 3.0, 0.0, 1.0, 0.0);
  cv::Point2f q(160.0f, 120.0f);
  EXPECT_EQ(refiner.refine(anchor, moved, q, &rho), AnchorOutcome::kReanchor);
  EXPECT_EQ(q, cv::Point2f(160.0f, 120.0f));
  AnchorRefinerOptions wide;
  wide.max_shift_px = 4.0;
  AnchorPatchRefiner wider(wide);
  EXPECT_EQ(wider.refine(anchor, moved, q, &rho), AnchorOutcome::kRefined);
  EXPECT_NEAR(q.x, 163.0f, 0.05f);
  EXPECT_NEAR(q.y, 120.0f, 0.05f);
}

TEST(AnchorPatchRefiner, ABlankPatchIsNeverRefined) {
  const cv::Mat blank(240, 320, CV_8UC1, cv::Scalar(90));
  AnchorPatchRefiner refiner;
  AnchorPatch anchor;
  refiner.makeAnchor(blank, cv::Point2f(100.0f, 100.0f), anchor);
  EXPECT_FALSE(anchor.usable);
  cv::Point2f p(100.5f, 100.5f);
  EXPECT_NE(refiner.refine(anchor, blank, p), AnchorOutcome::kRefined);
  EXPECT_EQ(p, cv::Point2f(100.5f, 100.5f));
}

TEST(AnchorPatchRefiner, InvalidOptionsAreRefused) {
  auto with = [](auto change) {
    AnchorRefinerOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(AnchorPatchRefiner(with([](auto& o) { o.window = 20; })), std::invalid_argument);
  EXPECT_THROW(AnchorPatchRefiner(with([](auto& o) { o.window = 3; })), std::invalid_argument);
  EXPECT_THROW(AnchorPatchRefiner(with([](auto& o) { o.epsilon_px = 0.0; })), std::invalid_argument);
  EXPECT_THROW(AnchorPatchRefiner(with([](auto& o) { o.max_shift_px = 0.0; })), std::invalid_argument);
  EXPECT_THROW(AnchorPatchRefiner(with([](auto& o) { o.min_correlation = 1.5; })), std::invalid_argument);
  EXPECT_NO_THROW(AnchorPatchRefiner(AnchorRefinerOptions{}));
}

}  // namespace
}  // namespace supervins::features

#include <gtest/gtest.h>

#include "supervins/features/spread_mask.h"

namespace supervins::features {
namespace {

TEST(SpreadMask, LongerTracksWinAndTheirDiscsAreTaken) {
  SpreadMask mask;
  // Point 1 is the longest track; point 0 is 10 px from it (inside a 30 px radius) and must
  // go; point 2 is 40 px away and stays; point 3 is 20 px from point 2 and shorter, so goes.
  const std::vector<cv::Point2f> points = {{100, 100}, {110, 100}, {150, 100}, {150, 120}};
  const std::vector<int> lengths = {2, 9, 5, 1};
  std::vector<std::uint8_t> keep;
  mask.build(cv::Size(640, 480), 30.0, points, lengths, keep);
  EXPECT_EQ(keep, (std::vector<std::uint8_t>{0, 1, 1, 0}));
  const cv::Mat& free = mask.freeMask();
  ASSERT_EQ(free.size(), cv::Size(640, 480));
  EXPECT_EQ(free.at<std::uint8_t>(100, 110), 0);   // centre of a kept point (row, col)
  EXPECT_EQ(free.at<std::uint8_t>(100, 135), 0);   // 25 px from point 1: inside its disc
  EXPECT_EQ(free.at<std::uint8_t>(100, 75), 255);  // 35 px from point 1, 75 px from point 2
  EXPECT_EQ(free.at<std::uint8_t>(400, 400), 255);
}

TEST(SpreadMask, EqualLengthsKeepTheEarlierPoint) {
  SpreadMask mask;
  std::vector<std::uint8_t> keep;
  mask.build(cv::Size(100, 100), 10.0, {{50, 50}, {52, 50}}, {3, 3}, keep);
  EXPECT_EQ(keep, (std::vector<std::uint8_t>{1, 0}));
}

TEST(SpreadMask, PointsOutsideTheImageAreDropped) {
  SpreadMask mask;
  std::vector<std::uint8_t> keep;
  mask.build(cv::Size(100, 100), 5.0, {{-3, 50}, {50, 120}, {20, 20}}, {1, 1, 1}, keep);
  EXPECT_EQ(keep, (std::vector<std::uint8_t>{0, 0, 1}));
}

TEST(SpreadMask, MismatchedInputsThrow) {
  SpreadMask mask;
  std::vector<std::uint8_t> keep;
  EXPECT_THROW(mask.build(cv::Size(10, 10), 1.0, {{1, 1}}, {}, keep), std::invalid_argument);
}

}  // namespace
}  // namespace supervins::features

#include <gtest/gtest.h>

#include "supervins/eval/association.h"

namespace supervins::eval {
namespace {

Trajectory stamps(const std::vector<double>& seconds) {
  Trajectory t;
  for (const double s : seconds) {
    StampedPose p;
    p.t = fromSeconds(s);
    t.push_back(p);
  }
  return t;
}

TEST(Association, ClosestPairsFirstOneToOne) {
  // est 1.004 is closest to gt 1.00 (4 ms); est 1.009 would also reach gt 1.00 but it is taken,
  // so it pairs with nothing (gt 1.02 is 11 ms away, over the 10 ms limit).
  const Trajectory gt = stamps({1.00, 1.02, 1.04});
  const Trajectory est = stamps({1.004, 1.009, 1.041});
  AssociationOptions options;
  options.max_dt = fromSeconds(0.01);
  const IndexPairs pairs = associateByTime(gt, est, options);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], std::make_pair(std::size_t{0}, std::size_t{0}));
  EXPECT_EQ(pairs[1], std::make_pair(std::size_t{2}, std::size_t{2}));
}

TEST(Association, GreedyOrderIsByDifference) {
  // Two estimates compete for one ground-truth pose: the closer one wins even though the
  // other comes first in time.
  const Trajectory gt = stamps({2.0});
  const Trajectory est = stamps({1.992, 2.003});
  const IndexPairs pairs = associateByTime(gt, est, {});
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].second, 1u);
}

TEST(Association, MaxDtIsStrict) {
  const Trajectory gt = stamps({1.0});
  AssociationOptions options;
  options.max_dt = fromSeconds(0.02);
  EXPECT_TRUE(associateByTime(gt, stamps({1.02}), options).empty());
  EXPECT_EQ(associateByTime(gt, stamps({1.0199}), options).size(), 1u);
}

TEST(Association, HandlesGapsAndOffsets) {
  // Ground truth at 100 Hz with a gap from 2 s to 3 s; estimate at 10 Hz, 0.5 s late.
  std::vector<double> gt_s, est_s;
  for (int i = 0; i <= 500; ++i) {
    const double t = i * 0.01;
    if (t > 2.0 && t < 3.0) continue;
    gt_s.push_back(t);
  }
  for (int i = 0; i <= 50; ++i) est_s.push_back(0.5 + i * 0.1);
  const Trajectory gt = stamps(gt_s);
  const Trajectory est = stamps(est_s);
  AssociationOptions options;
  options.max_dt = fromSeconds(0.004);
  options.offset = fromSeconds(-0.5);
  const IndexPairs pairs = associateByTime(gt, est, options);
  // Estimates cover 0..5 s after the offset; those in (2, 3) s fall in the gap (9 of them).
  EXPECT_EQ(pairs.size(), 51u - 9u);
  for (const auto& [i, j] : pairs) EXPECT_LE(std::llabs(gt[i].t - (est[j].t + options.offset)), fromSeconds(0.004));
  for (std::size_t k = 1; k < pairs.size(); ++k) EXPECT_LT(pairs[k - 1].first, pairs[k].first);
}

TEST(Association, ByIndexUsesTheShorterLength) {
  EXPECT_EQ(associateByIndex(stamps({1, 2, 3}), stamps({1, 2})).size(), 2u);
}

}  // namespace
}  // namespace supervins::eval

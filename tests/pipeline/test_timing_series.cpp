#include <gtest/gtest.h>

#include "supervins/pipeline/timing_series.h"

namespace supervins {
namespace {

TEST(TimingSeries, SummaryUsesNearestRankPercentiles) {
  TimingSeries series;
  // 1..20 ms in shuffled order: mean 10.5; nearest-rank median = 10th value = 10; p95 = 19th.
  for (const double v : {7, 3, 20, 1, 15, 9, 12, 2, 18, 5, 11, 4, 19, 6, 14, 8, 16, 10, 13, 17}) series.add(v);
  const TimingSummary s = series.summary();
  EXPECT_EQ(s.count, 20U);
  EXPECT_DOUBLE_EQ(s.mean_ms, 10.5);
  EXPECT_DOUBLE_EQ(s.median_ms, 10.0);
  EXPECT_DOUBLE_EQ(s.p95_ms, 19.0);
  EXPECT_DOUBLE_EQ(s.max_ms, 20.0);
}

TEST(TimingSeries, OneSampleAndNoSamples) {
  TimingSeries one;
  one.add(4.5);
  EXPECT_DOUBLE_EQ(one.summary().median_ms, 4.5);
  EXPECT_DOUBLE_EQ(one.summary().p95_ms, 4.5);
  const TimingSummary none = TimingSeries().summary();
  EXPECT_EQ(none.count, 0U);
  EXPECT_EQ(none.mean_ms, 0.0);
}

}  // namespace
}  // namespace supervins

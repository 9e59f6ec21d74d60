#include <gtest/gtest.h>

#include "supervins/common/time.h"

namespace supervins {
namespace {

TEST(Time, FormatsNineDecimalsExactly) {
  EXPECT_EQ(formatSeconds(1403715273262142976), "1403715273.262142976");
  EXPECT_EQ(formatSeconds(0), "0.000000000");
  EXPECT_EQ(formatSeconds(-1500000000), "-1.500000000");
  EXPECT_EQ(formatSeconds(5), "0.000000005");
}

TEST(Time, ParsesDecimalSecondsExactly) {
  EXPECT_EQ(parseSeconds("1403715273.262142976"), 1403715273262142976);
  EXPECT_EQ(parseSeconds("1403636580.83856"), 1403636580838560000);
  EXPECT_EQ(parseSeconds(" 12 "), 12 * kNsPerSecond);
  EXPECT_EQ(parseSeconds("-0.5"), -500000000);
  EXPECT_EQ(parseSeconds(".25"), 250000000);
  // The tenth decimal rounds.
  EXPECT_EQ(parseSeconds("0.0000000016"), 2);
  EXPECT_EQ(parseSeconds("0.0000000014"), 1);
}

TEST(Time, ParsesExponentForms) {
  // evo writes stamps like this; they go through double, as in the tools that wrote them.
  const auto t = parseSeconds("1.403715529112143517e+09");
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(static_cast<double>(*t - 1403715529112143517), 0.0, 300.0);
}

TEST(Time, RejectsGarbage) {
  for (const char* bad : {"", " ", "abc", "1.2.3", "1,5", "--1", "1e", "nan", "inf", "1e400", "99999999999999"}) {
    EXPECT_FALSE(parseSeconds(bad).has_value()) << bad;
  }
}

TEST(Time, RoundTripsThroughText) {
  for (TimestampNs t : {TimestampNs{1}, TimestampNs{1403715273262142976}, TimestampNs{-42}, TimestampNs{999999999}}) {
    EXPECT_EQ(parseSeconds(formatSeconds(t)), t);
  }
}

}  // namespace
}  // namespace supervins

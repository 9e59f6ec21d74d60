// Agreement with independent tools on real data: evo's own expected outputs (shipped in its
// test data) and the TUM RGB-D benchmark's evaluate_ate.py, as listed in
// ../shared/data/real/reference_ate_values.md. The references give six decimals; we require
// agreement to 1e-6 m, i.e. to every digit they give (the bound is 1e-4 m).

#include <gtest/gtest.h>

#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/trajectory_io.h"
#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins::eval {
namespace {

constexpr double kDigits = 1e-6;

struct Expected {
  double rmse, mean, median, max, min, std;
};

// Every statistic within kDigits of the reference's; a failure lists each one that is not.
::testing::AssertionResult statisticsMatch(const ErrorStatistics& s, const Expected& e) {
  test::CheckList checks;
  checks.expectNear(s.rmse, e.rmse, kDigits, "rmse");
  checks.expectNear(s.mean, e.mean, kDigits, "mean");
  checks.expectNear(s.median, e.median, kDigits, "median");
  checks.expectNear(s.max, e.max, kDigits, "max");
  checks.expectNear(s.min, e.min, kDigits, "min");
  checks.expectNear(s.std, e.std, kDigits, "std");
  return checks.result();
}

EvaluationResult evaluateKitti(const std::filesystem::path& dir, const std::string& estimate, AlignmentKind kind) {
  EvaluationOptions options;
  options.alignment = kind;
  options.pair_by_index = true;
  options.rpe.delta = 10.0;
  options.rpe.unit = RpeUnit::kMeters;
  return evaluateTrajectory(readTrajectory(dir / "KITTI_00_gt.txt"), readTrajectory(dir / estimate), options);
}

TEST(EvoAgreement, ApeSe3OrbKitti00) {
  SUPERVINS_REQUIRE_SHARED(dir, "data/real/evo_test_data");
  const auto r = evaluateKitti(dir, "KITTI_00_ORB.txt", AlignmentKind::kSe3);
  EXPECT_TRUE(statisticsMatch(r.ate_translation, {1.303450, 1.156997, 1.065625, 3.587949, 0.069313, 0.600282}));
}

TEST(EvoAgreement, ApeSe3SptamKitti00) {
  SUPERVINS_REQUIRE_SHARED(dir, "data/real/evo_test_data");
  const auto r = evaluateKitti(dir, "KITTI_00_SPTAM.txt", AlignmentKind::kSe3);
  EXPECT_TRUE(statisticsMatch(r.ate_translation, {3.738488, 3.490977, 3.642585, 7.768977, 0.694787, 1.337675}));
}

TEST(EvoAgreement, Rpe10mOrbKitti00) {
  SUPERVINS_REQUIRE_SHARED(dir, "data/real/evo_test_data");
  const auto r = evaluateKitti(dir, "KITTI_00_ORB.txt", AlignmentKind::kNone);
  ASSERT_TRUE(r.rpe_translation.has_value());
  EXPECT_TRUE(statisticsMatch(*r.rpe_translation, {0.226261, 0.169017, 0.138484, 1.272209, 0.025323, 0.150424}));
}

TEST(EvoAgreement, Rpe10mSptamKitti00) {
  SUPERVINS_REQUIRE_SHARED(dir, "data/real/evo_test_data");
  const auto r = evaluateKitti(dir, "KITTI_00_SPTAM.txt", AlignmentKind::kNone);
  ASSERT_TRUE(r.rpe_translation.has_value());
  EXPECT_TRUE(statisticsMatch(*r.rpe_translation, {0.276071, 0.222848, 0.178334, 1.206594, 0.018752, 0.162954}));
}

struct TumCase {
  const char* name;
  const char* ground_truth;
  const char* estimate;
  std::size_t pairs;
  double rmse, mean, median;
};

class TumToolAgreement : public ::testing::TestWithParam<TumCase> {};

TEST_P(TumToolAgreement, AteSe3WithTwentyMillisecondAssociation) {
  SUPERVINS_REQUIRE_SHARED(real, "data/real");
  const TumCase& c = GetParam();
  EvaluationOptions options;
  options.alignment = AlignmentKind::kSe3;
  options.association.max_dt = fromSeconds(0.02);
  const auto r = evaluateTrajectory(readTrajectory(real / c.ground_truth), readTrajectory(real / c.estimate), options);
  EXPECT_EQ(r.pairs.size(), c.pairs);
  EXPECT_NEAR(r.ate_translation.rmse, c.rmse, kDigits);
  EXPECT_NEAR(r.ate_translation.mean, c.mean, kDigits);
  EXPECT_NEAR(r.ate_translation.median, c.median, kDigits);
}

INSTANTIATE_TEST_SUITE_P(
    ReferenceValues, TumToolAgreement,
    ::testing::Values(TumCase{"fr1_xyz_rgbdslam", "evo_test_data/freiburg1_xyz-groundtruth.txt",
                              "evo_test_data/freiburg1_xyz-rgbdslam.txt", 786, 0.013473, 0.012029, 0.011176},
                      TumCase{"fr2_desk_orb", "evo_test_data/fr2_desk_groundtruth.txt",
                              "evo_test_data/fr2_desk_ORB.txt", 2223, 0.008144, 0.007514, 0.007432},
                      // EuRoC CSV ground truth read directly (the reference converted it to TUM first).
                      TumCase{"euroc_v1_02", "openvins_euroc_groundtruth/V1_02_medium.csv", "evo_test_data/V102.txt",
                              794, 0.091686, 0.081470, 0.077796}),
    [](const ::testing::TestParamInfo<TumCase>& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace supervins::eval

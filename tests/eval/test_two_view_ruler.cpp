// The frame-pair ruler's geometry on synthetic pairs with exact ground truth: correspondences
// projected from known points recover the relative pose (small rotation and translation-direction
// errors), precision counts exactly the correspondences on the ground-truth epipolar lines, the
// wrong ground truth is caught, and too few correspondences count as a failed pose.

#include <cmath>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "supervins/eval/two_view_ruler.h"
#include "support/test_support.h"

namespace supervins::eval {
namespace {

constexpr double kFocal = 458.0;

struct SyntheticPair {
  std::vector<Eigen::Vector2d> x0, x1;
  Eigen::Isometry3d T_B_A = Eigen::Isometry3d::Identity();
};

/// `n` points 3-8 m in front of camera A, seen from B with `noise_px` Gaussian pixel noise; the
/// last `outliers` of them get a random position in B instead.
SyntheticPair makePair(int n, int outliers, double noise_px, unsigned seed,
                       const Eigen::Vector3d& translation = Eigen::Vector3d(0.08, -0.02, 0.03)) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-2.0, 2.0), uy(-1.5, 1.5), uz(3.0, 8.0), img_x(-0.8, 0.8), img_y(-0.5, 0.5);
  std::normal_distribution<double> noise(0.0, noise_px / kFocal);
  SyntheticPair pair;
  pair.T_B_A.linear() = Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).matrix();
  pair.T_B_A.translation() = translation;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d X(ux(rng), uy(rng), uz(rng));
    const Eigen::Vector3d Y = pair.T_B_A * X;
    pair.x0.push_back(X.head<2>() / X.z());
    if (k >= n - outliers) {
      pair.x1.emplace_back(img_x(rng), img_y(rng));
    } else {
      pair.x1.push_back(Y.head<2>() / Y.z() + Eigen::Vector2d(noise(rng), noise(rng)));
    }
  }
  return pair;
}

TEST(TwoViewRuler, RecoversTheRelativePoseAndCountsCorrectMatches) {
  const SyntheticPair pair = makePair(500, 100, 0.3, 7);
  const TwoViewScore s = scoreTwoView(pair.x0, pair.x1, pair.T_B_A, kFocal);
  ASSERT_TRUE(s.pose_found);
  EXPECT_EQ(s.correspondences, 500);
  EXPECT_LT(s.rotation_error_deg, 0.1);
  EXPECT_LT(s.translation_error_deg, 3.0);
  EXPECT_NEAR(s.baseline_m, pair.T_B_A.translation().norm(), 1e-12);
  EXPECT_NEAR(s.true_rotation_deg, 3.0, 1e-9);
  // 400 inliers with 0.3 px noise lie within 1 px of their lines (all but a few); of the 100
  // random positions only the few that happen to fall within 1 px of their line count.
  EXPECT_NEAR(s.precision, 0.8, 0.02);
  EXPECT_GE(s.ransac_inliers, 380);
  EXPECT_LE(s.ransac_inliers, 420);
}

TEST(TwoViewRuler, SmallBaselineAgainstDeepScene) {
  // One frame at 20 Hz: 3 cm against 3-8 m of depth, 100-270 baselines away (recoverPose's
  // default treats points beyond 50 baselines as at infinity and leaves its choice to chance).
  const SyntheticPair pair = makePair(300, 0, 0.3, 5, Eigen::Vector3d(0.02, 0.02, -0.01));
  const TwoViewScore s = scoreTwoView(pair.x0, pair.x1, pair.T_B_A, kFocal);
  ASSERT_TRUE(s.pose_found);
  EXPECT_LT(s.rotation_error_deg, 0.2);
  EXPECT_GT(s.precision, 0.95);
}

TEST(TwoViewRuler, TheWrongGroundTruthShows) {
  const SyntheticPair pair = makePair(300, 0, 0.3, 11);
  const TwoViewScore right = scoreTwoView(pair.x0, pair.x1, pair.T_B_A, kFocal);
  // The inverse motion: rotation error about twice the 3 deg, and only the correspondences that
  // happen to lie near the wrong epipolar lines count as correct.
  const TwoViewScore wrong = scoreTwoView(pair.x0, pair.x1, pair.T_B_A.inverse(), kFocal);
  ASSERT_TRUE(wrong.pose_found);
  EXPECT_GT(wrong.rotation_error_deg, 5.0);
  EXPECT_GT(right.precision, 0.95);
  EXPECT_LT(wrong.precision, 0.5 * right.precision);
}

TEST(TwoViewRuler, TooFewCorrespondencesAreAFailedPose) {
  SyntheticPair pair = makePair(4, 0, 0.0, 3);
  const TwoViewScore s = scoreTwoView(pair.x0, pair.x1, pair.T_B_A, kFocal);
  EXPECT_FALSE(s.pose_found);
  EXPECT_EQ(s.rotation_error_deg, 180.0);
  EXPECT_EQ(s.translation_error_deg, 180.0);  // the 8.8 cm baseline is observable
  EXPECT_DOUBLE_EQ(s.precision, 1.0);         // exact projections lie on their lines
  TwoViewOptions short_baseline;
  short_baseline.min_baseline_m = 0.5;
  EXPECT_TRUE(std::isnan(scoreTwoView(pair.x0, pair.x1, pair.T_B_A, kFocal, short_baseline).translation_error_deg));
}

TEST(TwoViewRuler, EpipolarDistanceIsThePointToLineDistance) {
  // Sideways motion: epipolar lines are the image rows, so the distance is the row offset.
  Eigen::Matrix3d E;
  E << 0, 0, 0, 0, 0, -1, 0, 1, 0;  // [t]x for t = (1, 0, 0), R = I
  EXPECT_NEAR(symmetricEpipolarDistance(E, {0.1, 0.2}, {0.5, 0.2}), 0.0, 1e-15);
  EXPECT_NEAR(symmetricEpipolarDistance(E, {0.1, 0.2}, {0.5, 0.23}), 0.03, 1e-12);
  EXPECT_NEAR(symmetricEpipolarDistance(E, {0.1, 0.2}, {-0.4, 0.15}), 0.05, 1e-12);
}

TEST(TwoViewRuler, InterpolatesPosesBetweenStamps) {
  Trajectory trajectory(2);
  trajectory[0].t = 1'000;
  trajectory[1].t = 3'000;
  trajectory[1].p = Eigen::Vector3d(2.0, 0.0, -4.0);
  trajectory[1].q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  const auto mid = interpolatePose(trajectory, 2'000);
  ASSERT_TRUE(mid);
  EXPECT_TRUE(mid->translation().isApprox(Eigen::Vector3d(1.0, 0.0, -2.0)));
  EXPECT_NEAR(Eigen::AngleAxisd(mid->linear()).angle(), 0.2, 1e-12);
  EXPECT_TRUE(interpolatePose(trajectory, 3'000)->translation().isApprox(trajectory[1].p));
  EXPECT_FALSE(interpolatePose(trajectory, 999));
  EXPECT_FALSE(interpolatePose(trajectory, 3'001));
}

// `supervins pair-ruler` end to end on a few pairs of the real MH_05 clip with the KLT front end:
// at gap 1 the pose is within a tenth of a degree (0.02 deg measured over 40 pairs, docs/benchmarks.md)
// and nearly every track is kept and correct; 20 frames later far fewer tracks survive.
TEST(PairRulerCommand, KltOnTheRealClip) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/euroc_MH05_clip_10s");
  const std::filesystem::path dir = test::scratchDir("pair_ruler_klt");
  const std::string base =
      fmt::format("{} pair-ruler --config {} --frontend klt --gaps 1,20 --stride 50", test::supervinsBinary().string(),
                  (test::sourceDir() / "config" / "euroc_mono_imu.yaml").string());
  const auto result =
      test::runCommand(fmt::format("{} --dataset {} --json {}", base, clip.string(), (dir / "klt.json").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  std::ifstream in(dir / "klt.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["gaps"].size(), 2u);
  const auto& g1 = j["gaps"][0];
  const auto& g20 = j["gaps"][1];
  EXPECT_EQ(g1["gap"], 1);
  EXPECT_EQ(g1["pairs"], 4);  // start frames 0, 50, 100, 150
  EXPECT_EQ(g20["pairs"], 4);
  EXPECT_LT(g1["median_rotation_error_deg"].get<double>(), 0.1);
  EXPECT_GT(g1["median_survival"].get<double>(), 0.8);
  EXPECT_GT(g1["median_precision"].get<double>(), 0.9);
  EXPECT_LT(g20["median_survival"].get<double>(), 0.5 * g1["median_survival"].get<double>());
  EXPECT_EQ(j["pairs"].size(), 8u);

  // Without ground truth: exit 1, naming the file.
  const std::filesystem::path bare = test::scratchDir("pair_ruler_bare");
  std::filesystem::create_directories(bare / "mav0");
  std::filesystem::create_directory_symlink(clip / "mav0" / "cam0", bare / "mav0" / "cam0");
  const auto bad = test::runCommand(fmt::format("{} --dataset {}", base, bare.string()));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("state_groundtruth_estimate0/data.csv"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace supervins::eval

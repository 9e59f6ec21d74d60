// Geometric verification: PnP RANSAC recovers the relative pose of two keyframes from matches
// with outliers, and refuses random matches, too few matches and poses whose gravity
// disagrees with the VIO.

#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/loop/geometric_verifier.h"
#include "supervins/loop/loop_keyframe.h"
#include "synthetic_scene.h"

namespace supervins::loop {
namespace {

struct Pair {
  LoopKeyframe candidate, query;
  std::vector<KeyframeMatch> matches;
  int correct = 0;  ///< matches whose partner is the true one
  Eigen::Isometry3d T_candidate_query_true;
  Eigen::Matrix3d R_candidate, R_query;
};

// Two keyframes 0.6 m and 8 deg apart looking at the same wall; `outliers` of the matches are
// wrong (a random partner).
Pair makePair(double outlier_fraction, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const synthetic::Scene scene = synthetic::cylinderScene(1500, 12.0, 32, rng);
  const Eigen::Isometry3d T_c = synthetic::circlePose(3.0, 0.3);
  const Eigen::Isometry3d T_q = synthetic::circlePose(3.2, 0.3 + 8.0 * std::numbers::pi / 180.0);
  const synthetic::CameraModel camera;
  synthetic::ObservationNoise noise;
  std::vector<int> c_landmarks, q_landmarks;
  const LoopKeyframeInput c_in = synthetic::observe(scene, 0, T_c, T_c, camera, noise, rng, &c_landmarks);
  const LoopKeyframeInput q_in = synthetic::observe(scene, 1, T_q, T_q, camera, noise, rng, &q_landmarks);
  Pair pair;
  pair.candidate = makeLoopKeyframe(c_in, 32);
  pair.query = makeLoopKeyframe(q_in, 32);
  pair.T_candidate_query_true = T_c.inverse() * T_q;
  pair.R_candidate = T_c.linear();
  pair.R_query = T_q.linear();
  // True correspondences: the same landmark.
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<std::uint32_t> any(0, static_cast<std::uint32_t>(pair.candidate.size() - 1));
  for (std::uint32_t i = 0; i < q_landmarks.size(); ++i) {
    for (std::uint32_t j = 0; j < c_landmarks.size(); ++j) {
      if (q_landmarks[i] == c_landmarks[j]) {
        const std::uint32_t partner = u(rng) < outlier_fraction ? any(rng) : j;
        pair.matches.push_back({i, partner});
        pair.correct += partner == j ? 1 : 0;
        break;
      }
    }
  }
  return pair;
}

TEST(GeometricVerifier, RecoversTheRelativePoseDespiteOutliers) {
  const Pair pair = makePair(0.4, 3);
  ASSERT_GT(pair.matches.size(), 150u);
  GeometricVerifierConfig config;
  config.focal_length_px = synthetic::CameraModel{}.focal_px;
  const GeometricVerifier verifier(config);
  const VerificationOutcome outcome =
      verifier.verify(pair.query, pair.candidate, pair.matches, pair.R_query, pair.R_candidate);
  ASSERT_TRUE(outcome.loop) << outcome.rejection;
  // RANSAC must keep nearly all right matches: their reprojection error (0.5 px pixel noise,
  // ~0.7 px from 2 cm point noise at 9 m, ~0.9 px together) is 3.5 sigma inside 3 px, so
  // fewer than 2 % fall outside. A wrong partner reprojects
  // within 3 px of its feature with probability ~1e-4 (a 3 px disc in a 640x480 image), so
  // hardly any wrong match gets in.
  EXPECT_GE(outcome.inliers, static_cast<int>(0.95 * pair.correct));
  EXPECT_LE(outcome.inliers, pair.correct + 2);
  // 0.5 px pixel noise and 2 cm point noise at ~9 m: a few cm and a few tenths of a degree.
  const Eigen::Isometry3d error = pair.T_candidate_query_true.inverse() * outcome.loop->T_candidate_query;
  EXPECT_LT(error.translation().norm(), 0.05);
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / std::numbers::pi, 0.3);
  EXPECT_EQ(outcome.loop->inlier_matches.size(), static_cast<std::size_t>(outcome.inliers));
}

// The loop edge's covariance (what the pose graph weights it by) comes from the inliers: a loop
// verified on 30 of the matches is looser than one on all of them, and both cover the actual
// error of their pose.
TEST(GeometricVerifier, TheLoopCovarianceGrowsWithFewerInliersAndCoversTheError) {
  const Pair pair = makePair(0.0, 7);
  ASSERT_GT(pair.matches.size(), 200u);
  GeometricVerifierConfig config;
  config.focal_length_px = synthetic::CameraModel{}.focal_px;
  config.min_pixel_sigma_px = 0.1;  // let the residuals speak
  config.max_translation_sigma_m = 0.0;  // no limit (30 matches of points 9 m away are loose)
  const GeometricVerifier verifier(config);
  const auto verify = [&](std::size_t count) {
    std::vector<KeyframeMatch> some(pair.matches.begin(), pair.matches.begin() + static_cast<long>(count));
    return verifier.verify(pair.query, pair.candidate, some, pair.R_query, pair.R_candidate);
  };
  const VerificationOutcome all = verify(pair.matches.size());
  const VerificationOutcome few = verify(30);
  ASSERT_TRUE(all.loop) << all.rejection;
  ASSERT_TRUE(few.loop) << few.rejection;
  const auto sigma_m = [](const VerifiedLoop& loop) { return std::sqrt(loop.covariance.topLeftCorner<3, 3>().trace()); };
  const auto sigma_yaw = [](const VerifiedLoop& loop) { return std::sqrt(loop.covariance(3, 3)); };
  // sigma ~ 1/sqrt(inliers): 200+ against 30 is >= 2.5x; ask for 2x.
  EXPECT_GT(sigma_m(*few.loop), 2.0 * sigma_m(*all.loop)) << sigma_m(*few.loop) << " vs " << sigma_m(*all.loop);
  EXPECT_GT(sigma_yaw(*few.loop), 2.0 * sigma_yaw(*all.loop));
  // The residuals' RMS is the image noise plus the points' (0.5 px + 2 cm at ~9 m: ~0.9 px).
  EXPECT_GT(all.loop->rms_reprojection_px, 0.5);
  EXPECT_LT(all.loop->rms_reprojection_px, 1.5);
  for (const VerificationOutcome* o : {&all, &few}) {
    const Eigen::Isometry3d& T = o->loop->T_candidate_query;
    const double yaw_error = normalizeAngle(yawPitchRoll(pair.R_candidate * T.linear()).yaw -
                                            yawPitchRoll(pair.R_candidate * pair.T_candidate_query_true.linear()).yaw);
    Eigen::Vector4d error;
    error << T.translation() - pair.T_candidate_query_true.translation(), yaw_error;
    // Chi-square with 4 degrees of freedom: p = 0.999 at 18.5.
    const double chi2 = error.dot(o->loop->covariance.ldlt().solve(error));
    EXPECT_LT(chi2, 18.5) << "error " << error.transpose() << ", sigmas "
                          << o->loop->covariance.diagonal().cwiseSqrt().transpose();
    EXPECT_TRUE(o->loop->covariance.allFinite());
    EXPECT_GT(o->loop->covariance.determinant(), 0.0);
  }
  // Points uncertain in depth (5 % of ~9 m: 0.45 m along each ray) loosen the loop: the query
  // sees them from 0.6 m away (~4 deg of parallax), so each adds ~1.5 px along its epipolar
  // line, mostly in the direction PnP's translation already is loosest in (1.2x here).
  config.point_depth_sigma_fraction = 0.05;
  const GeometricVerifier depth_aware(config);
  const VerificationOutcome loose =
      depth_aware.verify(pair.query, pair.candidate, pair.matches, pair.R_query, pair.R_candidate);
  ASSERT_TRUE(loose.loop) << loose.rejection;
  EXPECT_GT(sigma_m(*loose.loop), 1.12 * sigma_m(*all.loop)) << sigma_m(*loose.loop) << " vs " << sigma_m(*all.loop);
  // A limit between the two refuses the loose 30-match loop and keeps the precise one.
  config.point_depth_sigma_fraction = 0.0;
  config.max_translation_sigma_m = 0.5 * (sigma_m(*few.loop) + sigma_m(*all.loop));
  const GeometricVerifier limited(config);
  EXPECT_TRUE(limited.verify(pair.query, pair.candidate, pair.matches, pair.R_query, pair.R_candidate).loop);
  std::vector<KeyframeMatch> some(pair.matches.begin(), pair.matches.begin() + 30);
  const VerificationOutcome refused = limited.verify(pair.query, pair.candidate, some, pair.R_query, pair.R_candidate);
  EXPECT_FALSE(refused.loop);
  EXPECT_NE(refused.rejection.find("too uncertain"), std::string::npos) << refused.rejection;
}

// Both directions: the query's points in the candidate image give a second, independent pose;
// fused, the loop is tighter than either and no less accurate. A reverse pose that contradicts
// the forward one is not fused.
TEST(GeometricVerifier, BothDirectionsFuseIntoATighterLoopAndADisagreeingOneIsRefused) {
  const Pair pair = makePair(0.0, 8);
  GeometricVerifierConfig config;
  config.focal_length_px = synthetic::CameraModel{}.focal_px;
  config.point_depth_sigma_fraction = 0.01;
  config.max_translation_sigma_m = 0.0;  // no limit: 40 matches of points 9 m away are loose
  const GeometricVerifier verifier(config);
  std::vector<KeyframeMatch> forward_matches(pair.matches.begin(), pair.matches.begin() + 40);
  std::vector<KeyframeMatch> reverse_matches;
  for (std::size_t k = 40; k < 80 && k < pair.matches.size(); ++k)
    reverse_matches.push_back({pair.matches[k].candidate, pair.matches[k].query});
  const VerificationOutcome forward =
      verifier.verify(pair.query, pair.candidate, forward_matches, pair.R_query, pair.R_candidate);
  const VerificationOutcome reverse =
      verifier.verify(pair.candidate, pair.query, reverse_matches, pair.R_candidate, pair.R_query);
  ASSERT_TRUE(forward.loop) << forward.rejection;
  ASSERT_TRUE(reverse.loop) << reverse.rejection;
  double chi2 = -1.0;
  const auto fused = fuseDirections(*forward.loop, *reverse.loop, pair.R_query, pair.R_candidate, 18.5, &chi2);
  ASSERT_TRUE(fused) << "chi2 " << chi2;
  EXPECT_EQ(fused->reverse_inliers, reverse.inliers);
  const auto sigma = [](const VerifiedLoop& l) { return std::sqrt(l.covariance.topLeftCorner<3, 3>().trace()); };
  EXPECT_LT(sigma(*fused), sigma(*forward.loop));
  EXPECT_LT(fused->covariance(3, 3), forward.loop->covariance(3, 3));
  const auto error = [&](const Eigen::Isometry3d& T) {
    return (T.translation() - pair.T_candidate_query_true.translation()).norm();
  };
  const double reverse_error = error(reverse.loop->T_candidate_query.inverse());
  // The fused pose lies between the two (information-weighted), so it is no worse than the worse.
  EXPECT_LE(error(fused->T_candidate_query), std::max(error(forward.loop->T_candidate_query), reverse_error) + 1e-3);
  EXPECT_LT(error(fused->T_candidate_query), 0.05);
  // Roll and pitch of the relative rotation stay the forward ones'.
  const Eigen::Matrix3d R_f = pair.R_candidate * forward.loop->T_candidate_query.linear();
  const Eigen::Matrix3d R_u = pair.R_candidate * fused->T_candidate_query.linear();
  EXPECT_NEAR(yawPitchRoll(R_f).pitch, yawPitchRoll(R_u).pitch, 1e-9);
  EXPECT_NEAR(yawPitchRoll(R_f).roll, yawPitchRoll(R_u).roll, 1e-9);
  // A reverse pose 0.5 m off (as a wrong match set would give): refused.
  VerifiedLoop wrong = *reverse.loop;
  wrong.T_candidate_query.translation() += Eigen::Vector3d(0.5, 0.0, 0.0);
  EXPECT_FALSE(fuseDirections(*forward.loop, wrong, pair.R_query, pair.R_candidate, 18.5, &chi2));
  EXPECT_GT(chi2, 18.5);
}

TEST(GeometricVerifier, RefusesRandomMatches) {
  const Pair pair = makePair(1.0, 4);
  const GeometricVerifier verifier;
  const VerificationOutcome outcome =
      verifier.verify(pair.query, pair.candidate, pair.matches, pair.R_query, pair.R_candidate);
  EXPECT_FALSE(outcome.loop);
  EXPECT_NE(outcome.rejection.find("PnP inliers"), std::string::npos) << outcome.rejection;
}

TEST(GeometricVerifier, RefusesTooFewMatchesWithPoints) {
  Pair pair = makePair(0.0, 5);
  pair.matches.resize(20);
  GeometricVerifierConfig config;
  config.min_inliers = 25;
  const GeometricVerifier verifier(config);
  const VerificationOutcome outcome =
      verifier.verify(pair.query, pair.candidate, pair.matches, pair.R_query, pair.R_candidate);
  EXPECT_FALSE(outcome.loop);
  EXPECT_NE(outcome.rejection.find("20 matches with 3D points < 25"), std::string::npos) << outcome.rejection;
}

TEST(GeometricVerifier, RefusesWhenGravityDisagreesWithTheVio) {
  const Pair pair = makePair(0.0, 6);
  const GeometricVerifier verifier;
  // The VIO says the query body is rolled by 20 deg; PnP says it is level.
  const Eigen::Matrix3d tilted =
      pair.R_query * Eigen::AngleAxisd(20.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const VerificationOutcome outcome =
      verifier.verify(pair.query, pair.candidate, pair.matches, tilted, pair.R_candidate);
  EXPECT_FALSE(outcome.loop);
  EXPECT_NE(outcome.rejection.find("gravity"), std::string::npos) << outcome.rejection;
  // A yaw offset of the VIO (drift) is fine: it cancels.
  const Eigen::Matrix3d drifted = yawRotation(0.5) * pair.R_query;
  EXPECT_TRUE(
      verifier.verify(pair.query, pair.candidate, pair.matches, drifted, yawRotation(0.5) * pair.R_candidate).loop);
}

TEST(LoopKeyframe, BadInputIsRefusedWithWhatIsWrong) {
  std::mt19937_64 rng(1);
  const synthetic::Scene scene = synthetic::cylinderScene(500, 12.0, 32, rng);
  const Eigen::Isometry3d T = synthetic::circlePose(3.0, 0.0);
  LoopKeyframeInput input = synthetic::observe(scene, 0, T, T, {}, {}, rng);
  ASSERT_GT(input.normalized.size(), 10u);
  EXPECT_NO_THROW(makeLoopKeyframe(input, 32));
  EXPECT_THROW(makeLoopKeyframe(input, 64), InputError);
  LoopKeyframeInput short_points = input;
  short_points.points_world.pop_back();
  EXPECT_THROW(makeLoopKeyframe(short_points, 32), InputError);
  LoopKeyframeInput nan = input;
  nan.descriptors(3, 3) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(makeLoopKeyframe(nan, 32), InputError);
  // Points move into the body frame; unknown points stay unknown.
  input.points_world[0] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const LoopKeyframe kf = makeLoopKeyframe(input, 32);
  EXPECT_FALSE(kf.hasPoint(0));
  EXPECT_TRUE(kf.hasPoint(1));
  EXPECT_LT((kf.points_body[1].cast<double>() - T.inverse() * input.points_world[1]).norm(), 1e-5);
}

}  // namespace
}  // namespace supervins::loop

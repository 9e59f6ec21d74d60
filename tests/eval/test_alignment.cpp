#include <gtest/gtest.h>

#include <random>

#include "supervins/eval/alignment.h"

namespace supervins::eval {
namespace {

std::vector<Eigen::Vector3d> randomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) points.emplace_back(u(rng), u(rng), 0.3 * u(rng));
  return points;
}

TEST(Alignment, RecoversAKnownSimilarity) {
  const auto est = randomPoints(200, 3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1.0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(1.5, -2.0, 0.25);
  const double s = 1.37;
  std::vector<Eigen::Vector3d> gt;
  for (const auto& p : est) gt.push_back(s * R * p + t);
  const Alignment a = alignPositions(est, gt, AlignmentKind::kSim3);
  EXPECT_NEAR(a.scale, s, 1e-9);
  EXPECT_LT((a.rotation - R).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.translation - t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Alignment, RecoversAKnownRigidTransform) {
  const auto est = randomPoints(100, 4);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-2.1, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(-3, 0.5, 7);
  std::vector<Eigen::Vector3d> gt;
  for (const auto& p : est) gt.push_back(R * p + t);
  const Alignment a = alignPositions(est, gt, AlignmentKind::kSe3);
  EXPECT_DOUBLE_EQ(a.scale, 1.0);
  EXPECT_LT((a.rotation - R).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.translation - t).cwiseAbs().maxCoeff(), 1e-9);
  // With a scale difference SE(3) must not absorb it.
  std::vector<Eigen::Vector3d> scaled;
  for (const auto& p : est) scaled.push_back(2.0 * (R * p) + t);
  EXPECT_DOUBLE_EQ(alignPositions(est, scaled, AlignmentKind::kSe3).scale, 1.0);
}

TEST(Alignment, PositionYawRecoversYawAndTranslation) {
  const auto est = randomPoints(50, 5);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(4, -1, 0.5);
  std::vector<Eigen::Vector3d> gt;
  for (const auto& p : est) gt.push_back(R * p + t);
  const Alignment a = alignPositions(est, gt, AlignmentKind::kPositionYaw);
  EXPECT_LT((a.rotation - R).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.translation - t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Alignment, PositionYawNeverTilts) {
  // The true transform has roll; 4-DoF alignment must keep z up and only fit yaw.
  const auto est = randomPoints(80, 6);
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  std::vector<Eigen::Vector3d> gt;
  for (const auto& p : est) gt.push_back(R * p);
  const Alignment a = alignPositions(est, gt, AlignmentKind::kPositionYaw);
  EXPECT_LT((a.rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  // And the yaw it finds is the best one: a small perturbation increases the cost.
  const auto cost = [&](const Eigen::Matrix3d& Rz, const Eigen::Vector3d& t) {
    double c = 0;
    for (std::size_t i = 0; i < est.size(); ++i) c += (gt[i] - (Rz * est[i] + t)).squaredNorm();
    return c;
  };
  const double best = cost(a.rotation, a.translation);
  for (const double d : {-1e-3, 1e-3}) {
    const Eigen::Matrix3d Rp = Eigen::AngleAxisd(d, Eigen::Vector3d::UnitZ()).toRotationMatrix() * a.rotation;
    EXPECT_GT(cost(Rp, a.translation), best);
  }
}

TEST(Alignment, NoneIsIdentityAndBadInputThrows) {
  const auto est = randomPoints(5, 7);
  const Alignment a = alignPositions(est, est, AlignmentKind::kNone);
  EXPECT_TRUE(a.rotation.isIdentity());
  EXPECT_THROW(alignPositions(randomPoints(2, 1), randomPoints(2, 2), AlignmentKind::kSe3), std::invalid_argument);
  EXPECT_THROW(alignPositions(randomPoints(3, 1), randomPoints(4, 2), AlignmentKind::kSe3), std::invalid_argument);
  const std::vector<Eigen::Vector3d> same(4, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(alignPositions(same, randomPoints(4, 2), AlignmentKind::kSim3), std::invalid_argument);
  EXPECT_THROW(parseAlignmentKind("se4"), std::invalid_argument);
  EXPECT_EQ(parseAlignmentKind("posyaw"), AlignmentKind::kPositionYaw);
}

}  // namespace
}  // namespace supervins::eval

// Every factor's analytic Jacobian against central differences on the blocks' tangent spaces,
// the pose manifold's algebra, and the marginalisation prior against a Schur complement
// computed independently from numeric Jacobians.

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <ceres/loss_function.h>
#include <gtest/gtest.h>

#include "../imu/synthetic_motion.h"
#include "numeric_jacobian.h"
#include "supervins/common/so3.h"
#include "supervins/estimator/imu_factor.h"
#include "supervins/estimator/marginalization.h"
#include "supervins/estimator/pose_manifold.h"
#include "supervins/estimator/reprojection_factors.h"
#include "supervins/imu/imu_preintegration.h"

namespace supervins {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Block = std::vector<double>;

// Central differences with h = 1e-6 have truncation error ~h^2 |f'''| ~ 1e-12 and rounding error
// ~1e-16 |f| / h ~ 1e-10 relative to the residual scale; 1e-6 relative to the largest Jacobian
// entry is well above both and far below any real Jacobian mistake (a wrong sign, transpose or
// missing term shows up at 1e-2 or more).
constexpr double kJacobianTolerance = 1e-6;

Quaterniond randomRotation(std::mt19937& rng, double max_angle = M_PI) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector3d axis(u(rng), u(rng), u(rng));
  return so3::exp(Vector3d(axis.normalized() * max_angle * std::abs(u(rng))));
}

Vector3d randomVector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Vector3d(u(rng), u(rng), u(rng));
}

Block poseBlock(const Vector3d& p, const Quaterniond& q) {
  Block b(7);
  setPose(b.data(), p, q);
  return b;
}

TEST(PoseManifold, PlusMinusRoundTrip) {
  std::mt19937 rng(1);
  const PoseManifold m;
  for (int trial = 0; trial < 20; ++trial) {
    const Block x = poseBlock(randomVector(rng, 3.0), randomRotation(rng));
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = randomVector(rng, 0.5);
    d.tail<3>() = randomVector(rng, 1.0);
    Block y(7);
    m.Plus(x.data(), d.data(), y.data());
    EXPECT_NEAR(Eigen::Map<const Quaterniond>(y.data() + 3).norm(), 1.0, 1e-12);
    Eigen::Matrix<double, 6, 1> back;
    m.Minus(y.data(), x.data(), back.data());
    EXPECT_LT((back - d).norm(), 1e-12);
    // Right perturbation: the rotation moves by Exp(dtheta) in the body frame.
    const Quaterniond expected = poseRotation(x.data()) * so3::exp(Vector3d(d.tail<3>()));
    EXPECT_LT(so3::angleBetween(poseRotation(y.data()), expected), 1e-12);
  }
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> J;
  const Block x = poseBlock(Vector3d::Zero(), Quaterniond::Identity());
  m.PlusJacobian(x.data(), J.data());
  EXPECT_EQ(J.topRows<6>(), (Eigen::Matrix<double, 6, 6>::Identity()));
  EXPECT_EQ(J.row(6).norm(), 0.0);
}

// ---- IMU factor -----------------------------------------------------------------------------

struct ImuFactorCase {
  ImuPreintegration pre;
  std::vector<Block> x;
};

ImuFactorCase makeImuCase(std::mt19937& rng, double duration) {
  const test::SyntheticMotion motion;
  const double t0 = 0.8, rate = 200.0;
  const Vector3d ba_lin(0.02, -0.03, 0.05), bg_lin(0.002, 0.001, -0.003);
  ImuFactorCase c;
  c.pre.reset(ImuNoise{}, motion.accel(t0), motion.gyro(t0), ba_lin, bg_lin);
  const int n = static_cast<int>(duration * rate);
  for (int k = 1; k <= n; ++k) {
    const double t = t0 + k / rate;
    c.pre.integrate(1.0 / rate, motion.accel(t), motion.gyro(t));
  }
  const double t1 = t0 + n / rate;
  // States near the truth, biases away from the linearisation point (so the bias-correction
  // terms of the Jacobian are exercised), all perturbed so that the residual is not zero.
  c.x.push_back(poseBlock(motion.position(t0) + randomVector(rng, 0.05),
                          motion.orientation(t0) * so3::exp(randomVector(rng, 0.02))));
  Block sbi(9), sbj(9);
  Eigen::Map<Vector3d>{sbi.data()} = motion.velocity(t0) + randomVector(rng, 0.05);
  Eigen::Map<Vector3d>{sbi.data() + 3} = ba_lin + randomVector(rng, 0.05);
  Eigen::Map<Vector3d>{sbi.data() + 6} = bg_lin + randomVector(rng, 0.01);
  c.x.push_back(sbi);
  c.x.push_back(poseBlock(motion.position(t1) + randomVector(rng, 0.05),
                          motion.orientation(t1) * so3::exp(randomVector(rng, 0.02))));
  Eigen::Map<Vector3d>{sbj.data()} = motion.velocity(t1) + randomVector(rng, 0.05);
  Eigen::Map<Vector3d>{sbj.data() + 3} = ba_lin + randomVector(rng, 0.05);
  Eigen::Map<Vector3d>{sbj.data() + 6} = bg_lin + randomVector(rng, 0.01);
  c.x.push_back(sbj);
  return c;
}

TEST(ImuFactor, AnalyticJacobiansMatchNumeric) {
  std::mt19937 rng(7);
  for (double duration : {0.05, 0.1, 0.5}) {
    for (int trial = 0; trial < 5; ++trial) {
      ImuFactorCase c = makeImuCase(rng, duration);
      const ImuFactor f(&c.pre, Vector3d(0.0, 0.0, -9.81));
      double extra = 0.0;
      const auto analytic = test::analyticJacobians(f, c.x, &extra);
      const auto numeric = test::numericJacobians(f, c.x);
      EXPECT_LT(test::relativeJacobianError(analytic, numeric), kJacobianTolerance)
          << "duration " << duration << " trial " << trial;
      EXPECT_EQ(extra, 0.0);
    }
  }
}

TEST(ImuFactor, ResidualIsWhitenedPreintegrationResidual) {
  std::mt19937 rng(8);
  ImuFactorCase c = makeImuCase(rng, 0.1);
  const Vector3d g(0.0, 0.0, -9.81);
  const ImuFactor f(&c.pre, g);
  const Eigen::VectorXd r = test::evaluateResidual(f, c.x);
  auto v3 = [](const Block& b, int o) { return Vector3d(b[o], b[o + 1], b[o + 2]); };
  const auto raw = c.pre.residual(v3(c.x[0], 0), poseRotation(c.x[0].data()), v3(c.x[1], 0), v3(c.x[1], 3),
                                  v3(c.x[1], 6), v3(c.x[2], 0), poseRotation(c.x[2].data()), v3(c.x[3], 0),
                                  v3(c.x[3], 3), v3(c.x[3], 6), g);
  // Whitening: r^T r = raw^T Sigma^-1 raw.
  const double mahalanobis = raw.dot(c.pre.covariance().ldlt().solve(raw));
  EXPECT_NEAR(r.squaredNorm() / mahalanobis, 1.0, 1e-6);
}

// ---- Reprojection factors -------------------------------------------------------------------

struct ReprojectionCase {
  FeatureMeasurement anchor, observed;
  Block pose_i, pose_j, cam0, cam1, lambda, td;
};

ReprojectionCase completeReprojectionCase(std::mt19937& rng, bool observed_by_cam1, ReprojectionCase c);

// A feature at 2-8 m in front of cam0 of frame i, seen from a nearby frame j; the measurement in
// j is its projection plus 1-2 px of noise; velocities and td values are random.
// With `frames`, the poses and cameras are taken from it instead of drawn.
ReprojectionCase makeReprojectionCase(std::mt19937& rng, bool observed_by_cam1, bool same_frame,
                                      const ReprojectionCase* frames = nullptr) {
  ReprojectionCase c;
  const Vector3d Pi = randomVector(rng, 3.0);
  const Quaterniond Qi = randomRotation(rng);
  const Vector3d Pj = same_frame ? Pi : Pi + randomVector(rng, 0.4);
  const Quaterniond Qj = same_frame ? Qi : Qi * so3::exp(randomVector(rng, 0.1));
  // Cameras looking sideways from the body (as on EuRoC), cam1 offset by an 11 cm baseline.
  const Quaterniond Rbc0 = Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY())) * so3::exp(randomVector(rng, 0.05));
  const Vector3d tbc0 = randomVector(rng, 0.05);
  const Quaterniond Rbc1 = Rbc0 * so3::exp(randomVector(rng, 0.02));
  const Vector3d tbc1 = tbc0 + Rbc0 * Vector3d(0.11, 0.0, 0.0);
  c.pose_i = poseBlock(Pi, Qi);
  c.pose_j = poseBlock(Pj, Qj);
  c.cam0 = poseBlock(tbc0, Rbc0);
  c.cam1 = poseBlock(tbc1, Rbc1);
  if (frames != nullptr) {
    c.pose_i = frames->pose_i;
    c.pose_j = frames->pose_j;
    c.cam0 = frames->cam0;
    c.cam1 = frames->cam1;
  }
  return completeReprojectionCase(rng, observed_by_cam1, c);
}

ReprojectionCase completeReprojectionCase(std::mt19937& rng, bool observed_by_cam1, ReprojectionCase c) {
  std::uniform_real_distribution<double> depth(2.0, 8.0);
  const Vector3d Pi = posePosition(c.pose_i.data()), Pj = posePosition(c.pose_j.data());
  const Quaterniond Qi = poseRotation(c.pose_i.data()), Qj = poseRotation(c.pose_j.data());
  const Quaterniond Rbc0 = poseRotation(c.cam0.data()), Rbc1 = poseRotation(c.cam1.data());
  const Vector3d tbc0 = posePosition(c.cam0.data()), tbc1 = posePosition(c.cam1.data());
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const Vector3d ray(u(rng), u(rng), 1.0);
  const double d = depth(rng);
  c.anchor.xy = ray.head<2>();
  c.anchor.velocity = Vector2d(u(rng), u(rng));
  c.anchor.td = 0.01 * u(rng);
  const Vector3d p_w = Qi * (Rbc0 * (ray * d) + tbc0) + Pi;
  const Quaterniond Rbc = observed_by_cam1 ? Rbc1 : Rbc0;
  const Vector3d tbc = observed_by_cam1 ? tbc1 : tbc0;
  const Vector3d p_c = Rbc.conjugate() * (Qj.conjugate() * (p_w - Pj) - tbc);
  EXPECT_GT(p_c.z(), 0.5);
  c.observed.xy = p_c.head<2>() / p_c.z() + Vector2d(u(rng), u(rng)) * (2.0 / 460.0);
  c.observed.velocity = Vector2d(u(rng), u(rng));
  c.observed.td = 0.01 * u(rng);
  c.lambda = {1.0 / d * (1.0 + 0.1 * u(rng))};
  c.td = {0.02 * u(rng)};
  return c;
}

/// A reprojection factor's analytic Jacobians against central differences; the lifted pose
/// Jacobians' 7th column must stay zero (PoseManifold's convention).
template <typename Factor>
::testing::AssertionResult jacobiansMatchNumeric(const Factor& f, const std::vector<Block>& x) {
  double extra = 0.0;
  const auto analytic = test::analyticJacobians(f, x, &extra);
  const double error = test::relativeJacobianError(analytic, test::numericJacobians(f, x));
  if (!(error < kJacobianTolerance))
    return ::testing::AssertionFailure() << "relative Jacobian error " << error << " >= " << kJacobianTolerance;
  if (extra != 0.0) return ::testing::AssertionFailure() << "the lifted pose Jacobians' 7th column is " << extra;
  return ::testing::AssertionSuccess();
}

TEST(ReprojectionFactors, TwoFrameOneCamJacobians) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const ReprojectionCase c = makeReprojectionCase(rng, false, false);
    const ReprojectionFactorTwoFrameOneCam f(c.anchor, c.observed, 460.0 / 1.5);
    const std::vector<Block> x = {c.pose_i, c.pose_j, c.cam0, c.lambda, c.td};
    EXPECT_TRUE(jacobiansMatchNumeric(f, x)) << "trial " << trial;
  }
}

TEST(ReprojectionFactors, TwoFrameTwoCamJacobians) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    const ReprojectionCase c = makeReprojectionCase(rng, true, false);
    const ReprojectionFactorTwoFrameTwoCam f(c.anchor, c.observed, 460.0 / 1.5);
    const std::vector<Block> x = {c.pose_i, c.pose_j, c.cam0, c.cam1, c.lambda, c.td};
    EXPECT_TRUE(jacobiansMatchNumeric(f, x)) << "trial " << trial;
  }
}

TEST(ReprojectionFactors, OneFrameTwoCamJacobians) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const ReprojectionCase c = makeReprojectionCase(rng, true, true);
    const ReprojectionFactorOneFrameTwoCam f(c.anchor, c.observed, 460.0 / 1.5);
    const std::vector<Block> x = {c.cam0, c.cam1, c.lambda, c.td};
    EXPECT_TRUE(jacobiansMatchNumeric(f, x)) << "trial " << trial;
  }
}

/// Where the anchor's ray at depth `d` appears in frame j's cam0 (or cam1): a noise-free measurement.
Vector2d trueProjection(const ReprojectionCase& c, double d, bool cam1) {
  const Quaterniond Qi = poseRotation(c.pose_i.data()), Qj = poseRotation(c.pose_j.data());
  const Vector3d Pi = posePosition(c.pose_i.data()), Pj = posePosition(c.pose_j.data());
  const Quaterniond R0 = poseRotation(c.cam0.data()), Rb = poseRotation((cam1 ? c.cam1 : c.cam0).data());
  const Vector3d t0 = posePosition(c.cam0.data()), tb = posePosition((cam1 ? c.cam1 : c.cam0).data());
  const Vector3d p_w = Qi * (R0 * (Vector3d(c.anchor.xy.x(), c.anchor.xy.y(), 1.0) * d) + t0) + Pi;
  const Vector3d p_c = Rb.conjugate() * (Qj.conjugate() * (p_w - Pj) - tb);
  return p_c.head<2>() / p_c.z();
}

TEST(ReprojectionFactors, StereoDisparityJacobians) {
  std::mt19937 rng(15);
  for (int trial = 0; trial < 20; ++trial) {
    const ReprojectionCase c1 = makeReprojectionCase(rng, true, false);
    const ReprojectionCase c0 = completeReprojectionCase(rng, false, c1);  // the same frames, a cam0 measurement
    const StereoDisparityFactor f(c1.anchor, c0.observed, c1.observed, 460.0 / 1.5);
    const std::vector<Block> x = {c1.pose_i, c1.pose_j, c1.cam0, c1.cam1, c1.lambda, c1.td};
    EXPECT_TRUE(jacobiansMatchNumeric(f, x)) << "trial " << trial;
  }
}

// The disparity residual measures what cam1 adds to cam0 in the same frame: zero at the truth,
// unchanged when both measurements move by the same offset (a drifted track that the stereo
// match followed), and 1 px of cam1 alone reads as 1 px.
TEST(ReprojectionFactors, StereoDisparityIgnoresAnErrorBothCamerasShare) {
  std::mt19937 rng(16);
  ReprojectionCase c = makeReprojectionCase(rng, true, false);
  const double d = 4.0;
  FeatureMeasurement z0, z1;
  z0.xy = trueProjection(c, d, false);
  z1.xy = trueProjection(c, d, true);
  c.lambda = {1.0 / d};
  c.td = {0.0};
  c.anchor.td = 0.0;
  const std::vector<Block> x = {c.pose_i, c.pose_j, c.cam0, c.cam1, c.lambda, c.td};
  EXPECT_LT(test::evaluateResidual(StereoDisparityFactor(c.anchor, z0, z1, 460.0 / 1.5), x).norm(), 1e-9);
  const Vector2d shared(0.8 / 460.0, -1.3 / 460.0);
  FeatureMeasurement s0 = z0, s1 = z1;
  s0.xy += shared;
  s1.xy += shared;
  EXPECT_LT(test::evaluateResidual(StereoDisparityFactor(c.anchor, s0, s1, 460.0 / 1.5), x).norm(), 1e-9);
  // ... which the plain cam1 reprojection residual counts in full.
  EXPECT_NEAR(test::evaluateResidual(ReprojectionFactorTwoFrameTwoCam(c.anchor, s1, 460.0 / 1.5), x).norm(),
              shared.norm() * 460.0 / 1.5, 1e-6);
  FeatureMeasurement only1 = z1;
  only1.xy.x() += 1.0 / 460.0;
  EXPECT_NEAR(test::evaluateResidual(StereoDisparityFactor(c.anchor, z0, only1, 460.0 / 1.5), x).norm(), 1.0 / 1.5,
              1e-9);
}

TEST(ReprojectionFactors, ZeroResidualAtTheTruth) {
  // Independent check of the residual itself: a noise-free measurement at the true depth and
  // equal td gives zero, and a 1 px shift gives sqrt_info / focal * 1 px = 1 / 1.5.
  std::mt19937 rng(14);
  ReprojectionCase c = makeReprojectionCase(rng, false, false);
  const double d = 4.0;
  c.observed.xy = trueProjection(c, d, false);
  c.lambda = {1.0 / d};
  c.td = {0.0};
  c.anchor.td = c.observed.td = 0.0;
  const ReprojectionFactorTwoFrameOneCam f(c.anchor, c.observed, 460.0 / 1.5);
  EXPECT_LT(test::evaluateResidual(f, {c.pose_i, c.pose_j, c.cam0, c.lambda, c.td}).norm(), 1e-9);
  c.observed.xy.x() += 1.0 / 460.0;
  const ReprojectionFactorTwoFrameOneCam g(c.anchor, c.observed, 460.0 / 1.5);
  EXPECT_NEAR(test::evaluateResidual(g, {c.pose_i, c.pose_j, c.cam0, c.lambda, c.td}).norm(), 1.0 / 1.5, 1e-9);
}

// ---- Marginalisation ------------------------------------------------------------------------

// A two-frame problem: frame 0 (pose, speed-bias) with three features anchored in it, frame 1,
// a shared extrinsic and td. Frame 0 and its features are marginalised.
struct SmallProblem {
  ImuFactorCase imu;
  std::vector<ReprojectionCase> features;
  Block cam0, td;
  std::vector<Block> lambdas;
};

SmallProblem makeSmallProblem(std::mt19937& rng) {
  SmallProblem p;
  p.imu = makeImuCase(rng, 0.1);
  ReprojectionCase frames = makeReprojectionCase(rng, false, false);
  frames.pose_i = p.imu.x[0];
  frames.pose_j = p.imu.x[2];
  for (int k = 0; k < 3; ++k) p.features.push_back(makeReprojectionCase(rng, false, false, &frames));
  p.cam0 = p.features[0].cam0;
  p.td = p.features[0].td;
  for (auto& c : p.features) p.lambdas.push_back(c.lambda);
  return p;
}

TEST(Marginalization, PriorEqualsSchurComplement) {
  std::mt19937 rng(21);
  SmallProblem p = makeSmallProblem(rng);
  std::vector<Block>& x = p.imu.x;  // pose0, sb0, pose1, sb1
  const Vector3d g(0.0, 0.0, -9.81);
  const double sqrt_info = 460.0 / 1.5;
  // Feature 2 gets a large error so that it sits in the Huber loss's linear region.
  p.features[2].observed.xy.x() += 20.0 / 460.0;
  const double huber = 1.0;
  const ceres::HuberLoss huber_loss(huber);

  Marginalizer marg;
  marg.addFactor(std::make_unique<ImuFactor>(&p.imu.pre, g), nullptr, {x[0].data(), x[1].data(), x[2].data(), x[3].data()},
                 {0, 1});
  for (int k = 0; k < 3; ++k) {
    marg.addFactor(std::make_unique<ReprojectionFactorTwoFrameOneCam>(p.features[k].anchor, p.features[k].observed, sqrt_info),
                   &huber_loss,
                   {x[0].data(), x[2].data(), p.cam0.data(), p.lambdas[k].data(), p.td.data()}, {0, 3});
  }
  const MarginalizationPrior prior = marg.marginalize();

  // Independent: stack numeric Jacobians of every residual over the tangent vector
  // [pose0(6) sb0(9) l0 l1 l2 | pose1(6) sb1(9) cam0(6) td(1)], weight each reprojection
  // residual by Huber's sqrt(rho') (exact for the linear region, where rho'' = 0 and the
  // Triggs correction reduces to that scaling; 1 in the quadratic region), form H = J^T J,
  // b = J^T r and reduce with a dense inverse.
  const int N = 6 + 9 + 3 + 6 + 9 + 6 + 1, m = 18;
  std::vector<Eigen::MatrixXd> rows_J;
  std::vector<Eigen::VectorXd> rows_r;
  {
    const ImuFactor f(&p.imu.pre, g);
    const auto J = test::numericJacobians(f, x);
    Eigen::MatrixXd Jf = Eigen::MatrixXd::Zero(15, N);
    Jf.block(0, 0, 15, 6) = J[0];
    Jf.block(0, 6, 15, 9) = J[1];
    Jf.block(0, 18, 15, 6) = J[2];
    Jf.block(0, 24, 15, 9) = J[3];
    rows_J.push_back(Jf);
    rows_r.push_back(test::evaluateResidual(f, x));
  }
  for (int k = 0; k < 3; ++k) {
    const ReprojectionFactorTwoFrameOneCam f(p.features[k].anchor, p.features[k].observed, sqrt_info);
    const std::vector<Block> xb = {x[0], x[2], p.cam0, p.lambdas[k], p.td};
    const auto J = test::numericJacobians(f, xb);
    const Eigen::VectorXd r = test::evaluateResidual(f, xb);
    const double norm = r.norm();
    const double w = norm <= huber ? 1.0 : std::sqrt(huber / norm);
    Eigen::MatrixXd Jf = Eigen::MatrixXd::Zero(2, N);
    Jf.block(0, 0, 2, 6) = J[0];
    Jf.block(0, 15 + k, 2, 1) = J[3];
    Jf.block(0, 18, 2, 6) = J[1];
    Jf.block(0, 33, 2, 6) = J[2];
    Jf.block(0, 39, 2, 1) = J[4];
    rows_J.push_back(w * Jf);
    rows_r.push_back(w * r);
  }
  ASSERT_GT(test::evaluateResidual(ReprojectionFactorTwoFrameOneCam(p.features[2].anchor, p.features[2].observed, sqrt_info),
                                   {x[0], x[2], p.cam0, p.lambdas[2], p.td})
                .norm(),
            3.0 * huber)
      << "feature 2 should be in Huber's linear region";
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N, N);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(N);
  for (std::size_t i = 0; i < rows_J.size(); ++i) {
    H += rows_J[i].transpose() * rows_J[i];
    b += rows_J[i].transpose() * rows_r[i];
  }
  const Eigen::MatrixXd Hmm = H.topLeftCorner(m, m), Hmr = H.topRightCorner(m, N - m);
  const Eigen::MatrixXd Hrr = H.bottomRightCorner(N - m, N - m);
  const Eigen::MatrixXd Hmm_inv = Hmm.inverse();
  const Eigen::MatrixXd H_schur = Hrr - Hmr.transpose() * Hmm_inv * Hmr;
  const Eigen::VectorXd b_schur = b.tail(N - m) - Hmr.transpose() * Hmm_inv * b.head(m);

  // The prior's blocks are pose1, sb1, cam0, td in first-appearance order: the same layout.
  ASSERT_EQ(prior.blocks().size(), 4u);
  EXPECT_EQ(prior.blocks()[0], x[2].data());
  EXPECT_EQ(prior.blocks()[1], x[3].data());
  EXPECT_EQ(prior.blocks()[2], p.cam0.data());
  EXPECT_EQ(prior.blocks()[3], p.td.data());
  ASSERT_EQ(prior.tangentDimension(), N - m);
  // Numeric Jacobians agree with the analytic ones to ~1e-7 relative (see kJacobianTolerance),
  // so H agrees to ~1e-6 relative; the Schur complement amplifies by Hmm's conditioning here
  // (~1e4), hence 1e-3 relative in Frobenius norm.
  EXPECT_LT((prior.information() - H_schur).norm() / H_schur.norm(), 1e-3);
  EXPECT_LT((prior.gradient() - b_schur).norm() / b_schur.norm(), 1e-3);
}

TEST(Marginalization, PriorFactorJacobianAndLinearisationPoint) {
  std::mt19937 rng(22);
  SmallProblem p = makeSmallProblem(rng);
  std::vector<Block>& x = p.imu.x;
  Marginalizer marg;
  marg.addFactor(std::make_unique<ImuFactor>(&p.imu.pre, Vector3d(0.0, 0.0, -9.81)), nullptr,
                 {x[0].data(), x[1].data(), x[2].data(), x[3].data()}, {0, 1});
  for (int k = 0; k < 3; ++k) {
    marg.addFactor(std::make_unique<ReprojectionFactorTwoFrameOneCam>(p.features[k].anchor, p.features[k].observed, 306.0),
                   nullptr, {x[0].data(), x[2].data(), p.cam0.data(), p.lambdas[k].data(), p.td.data()}, {0, 3});
  }
  const MarginalizationPrior prior = marg.marginalize();
  const MarginalizationFactor f(&prior);
  std::vector<Block> values = {x[2], x[3], p.cam0, p.td};
  // At the linearisation point the residual is r0.
  EXPECT_LT((test::evaluateResidual(f, values) - prior.residual0()).norm(), 1e-12);
  // Away from it (rotations moved by ~0.2 rad, so d Log / d theta differs from I), the
  // analytic Jacobian matches central differences.
  const PoseManifold pm;
  Eigen::Matrix<double, 6, 1> d;
  d << 0.1, -0.2, 0.05, 0.15, -0.1, 0.12;
  Block moved(7);
  pm.Plus(values[0].data(), d.data(), moved.data());
  values[0] = moved;
  pm.Plus(values[2].data(), d.data(), moved.data());
  values[2] = moved;
  for (double& v : values[1]) v += 0.05;
  values[3][0] += 0.003;
  double extra = 0.0;
  const auto analytic = test::analyticJacobians(f, values, &extra);
  EXPECT_LT(test::relativeJacobianError(analytic, test::numericJacobians(f, values)), kJacobianTolerance);
  EXPECT_EQ(extra, 0.0);
}

}  // namespace
}  // namespace supervins

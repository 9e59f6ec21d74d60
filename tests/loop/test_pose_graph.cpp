// 4-DoF pose graph: one loop edge corrects a drifting loop, roll and pitch are left alone, the
// yaw manifold wraps, fixed map nodes stay put, and merging an optimised copy moves the
// keyframes added meanwhile.

#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include <ceres/manifold_test_utils.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "supervins/loop/angle_manifold.h"
#include "supervins/loop/pose_graph.h"
#include "synthetic_scene.h"

namespace supervins::loop {
namespace {

constexpr double kPi = std::numbers::pi;

// A circle of radius 5 m over 60 s, a keyframe every 0.5 s, slightly tilted bodies (roll and
// pitch must survive), and a VIO drifting 0.1 deg/s in yaw and 1 cm/s in position.
struct DriftingCircle {
  Trajectory truth, vio;
  explicit DriftingCircle(int keyframes = 121) {
    for (int k = 0; k < keyframes; ++k) {
      const double t = 0.5 * k;
      Eigen::Isometry3d T = synthetic::circlePose(5.0, 2.0 * kPi * t / 60.0);
      T.linear() = T.linear() * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                   Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitY()).toRotationMatrix();
      const Eigen::Isometry3d V =
          synthetic::driftAt(t, 0.1 * kPi / 180.0, Eigen::Vector3d(0.01, -0.006, 0.002)).apply(T);
      truth.push_back(stamped(static_cast<TimestampNs>(t * 1e9), T));
      vio.push_back(stamped(static_cast<TimestampNs>(t * 1e9), V));
    }
  }
  static StampedPose stamped(TimestampNs t, const Eigen::Isometry3d& T) {
    StampedPose p;
    p.t = t;
    p.p = T.translation();
    p.q = Eigen::Quaterniond(T.linear());
    return p;
  }
};

Trajectory graphTrajectory(const PoseGraph& graph) {
  Trajectory out;
  for (NodeIndex i = 0; i < graph.size(); ++i) out.push_back(DriftingCircle::stamped(graph.node(i).t, graph.pose(i)));
  return out;
}

TEST(PoseGraph, OneLoopEdgeCorrectsADriftingLoop) {
  const DriftingCircle circle;
  PoseGraph graph;
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  // The loop: last keyframe (back at the start) seen from the first, as PnP would measure it.
  const NodeIndex last = static_cast<NodeIndex>(circle.vio.size() - 1);
  graph.addLoopEdge(0, last, circle.truth[0].isometry().inverse() * circle.truth[last].isometry());
  const double before = synthetic::positionRmse(graphTrajectory(graph), circle.truth);
  const double end_before = (graph.pose(last).translation() - circle.truth[last].p).norm();
  const PoseGraphSummary summary = graph.optimize();
  ASSERT_TRUE(summary.optimised);
  EXPECT_TRUE(summary.converged);
  EXPECT_EQ(summary.variable_nodes, static_cast<int>(circle.vio.size()) - 1);  // node 0 holds the gauge
  const double after = synthetic::positionRmse(graphTrajectory(graph), circle.truth);
  const double end_after = (graph.pose(last).translation() - circle.truth[last].p).norm();
  // The drift is ~0.7 m at the end of the lap. The loop edge pins the end to the start; what
  // is left is how the sequential edges share the drift out (linear in time, like the drift,
  // except for the lever arm of the yaw error), so we ask for a 3x smaller error overall and a
  // 20x smaller one at the loop.
  EXPECT_GT(end_before, 0.5);
  EXPECT_LT(after, before / 3.0) << "rmse before " << before << " after " << after;
  EXPECT_LT(end_after, end_before / 20.0) << "end error before " << end_before << " after " << end_after;
  // Roll and pitch are the VIO's, untouched.
  for (NodeIndex i = 0; i <= last; ++i) {
    const YawPitchRoll vio = yawPitchRoll(circle.vio[i].isometry().linear());
    const YawPitchRoll now = yawPitchRoll(graph.pose(i).linear());
    EXPECT_NEAR(now.pitch, vio.pitch, 1e-12);
    EXPECT_NEAR(now.roll, vio.roll, 1e-12);
  }
  // The drift correction maps the last VIO pose onto its corrected pose.
  const Eigen::Isometry3d mapped = graph.drift(1).apply(circle.vio[last].isometry());
  EXPECT_LT((mapped.translation() - graph.pose(last).translation()).norm(), 1e-9);
}

Eigen::Isometry3d truthBetween(const DriftingCircle& circle, NodeIndex i, NodeIndex j) {
  return circle.truth[i].isometry().inverse() * circle.truth[j].isometry();
}

TEST(PoseGraph, ALoopThatDriftCannotExplainIsImplausible) {
  const DriftingCircle circle;
  PoseGraph graph;
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  // The true loop asks for ~0.7 m over ~31 m travelled: within 0.5 m + 10 %.
  EXPECT_FALSE(graph.implausibleLoop(0, 120, truthBetween(circle, 0, 120)));
  // Perceptual aliasing: keyframe 60 (the far side, 10 m away) "recognised" as keyframe 10.
  const auto reason = graph.implausibleLoop(10, 60, Eigen::Isometry3d::Identity());
  ASSERT_TRUE(reason);
  EXPECT_NE(reason->find("m of drift over"), std::string::npos) << *reason;
  // A yaw jump of 30 deg is no drift either.
  Eigen::Isometry3d turned = truthBetween(circle, 0, 120);
  turned.linear() = turned.linear() * yawRotation(30.0 * kPi / 180.0);
  EXPECT_TRUE(graph.implausibleLoop(0, 120, turned));
}

TEST(PoseGraph, AWrongLoopThatDisagreesWithTheOthersIsSwitchedOff) {
  const DriftingCircle circle;
  PoseGraph graph;
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  for (const NodeIndex k : {0u, 4u, 6u}) graph.addLoopEdge(k, 120 - k, truthBetween(circle, k, 120 - k));
  // Plausible on its own (1.5 m over ~29 m), but 1.5 m off what the three others say.
  Eigen::Isometry3d wrong = truthBetween(circle, 2, 118);
  wrong.translation().x() += 1.5;
  EXPECT_FALSE(graph.implausibleLoop(2, 118, wrong));
  graph.addLoopEdge(2, 118, wrong);
  const PoseGraphSummary summary = graph.optimize();
  ASSERT_TRUE(summary.optimised);
  EXPECT_EQ(summary.rejected_loops, 1);
  EXPECT_TRUE(graph.edges().back().rejected);
  EXPECT_EQ(graph.loopEdgeCount(), 3u);
  EXPECT_LT((graph.pose(120).translation() - circle.truth[120].p).norm(), 0.03);
}

// A loop edge weighted by its covariance: a precise loop pulls the lap's end onto the start, a
// loose one (few inliers: decimetres) barely moves it, so a noisy loop cannot make a good VIO
// worse.
TEST(PoseGraph, ALooseLoopEdgeMovesTheGraphLessThanAPreciseOne) {
  const DriftingCircle circle;
  const NodeIndex last = static_cast<NodeIndex>(circle.vio.size() - 1);
  const auto endError = [&](double sigma_m) {
    PoseGraph graph;
    for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
    Eigen::Matrix4d covariance = Eigen::Vector4d(sigma_m * sigma_m, sigma_m * sigma_m, sigma_m * sigma_m,
                                                 std::pow(sigma_m * 10.0 * kPi / 180.0, 2))
                                     .asDiagonal();
    graph.addLoopEdge(0, last, truthBetween(circle, 0, last), covariance);
    EXPECT_TRUE(graph.optimize().optimised);
    return (graph.pose(last).translation() - circle.truth[last].p).norm();
  };
  const double vio = (circle.vio[last].p - circle.truth[last].p).norm();
  const double precise = endError(0.001);
  const double loose = endError(0.5);
  EXPECT_LT(precise, vio / 20.0) << "precise " << precise << ", vio " << vio;
  // 0.5 m against the chain's ~3 cm (120 edges of 5 mm): the loop gets ~0.4 % of the say.
  EXPECT_GT(loose, 0.9 * vio) << "loose " << loose << ", vio " << vio;
  // With covariance weighting off, the same edge gets the fixed 0.5 mm sigma.
  PoseGraphConfig fixed;
  fixed.loop_covariance = false;
  PoseGraph graph(fixed);
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  graph.addLoopEdge(0, last, truthBetween(circle, 0, last), Eigen::Matrix4d::Identity() * 25.0);
  graph.optimize();
  EXPECT_LT((graph.pose(last).translation() - circle.truth[last].p).norm(), vio / 20.0);
}

// The chi-square check: a loop whose correction is beyond what its covariance and the drift
// allowance explain is refused; the true loop, and a wrong one with a covariance wide enough
// to cover it, pass.
TEST(PoseGraph, ALoopWhoseCorrectionContradictsTheGraphIsRefused) {
  DriftingCircle circle(30);  // 14.5 s: ~0.15 m of drift over ~7.6 m
  PoseGraphConfig config;
  config.consistency_chi2 = 18.5;
  config.consistency_drift_fraction = 0.02;  // 15 cm sigma over 7.6 m
  config.consistency_drift_yaw_deg_per_m = 0.2;
  PoseGraph graph(config);
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  const Eigen::Matrix4d tight = Eigen::Vector4d(1e-4, 1e-4, 1e-4, 1e-6).asDiagonal();
  EXPECT_FALSE(graph.implausibleLoop(0, 29, truthBetween(circle, 0, 29), tight));
  // ~1 m off against a 0.15 m drift sigma per axis (chi2 41): refused.
  Eigen::Isometry3d wrong = truthBetween(circle, 0, 29);
  wrong.translation() += Eigen::Vector3d(0.6, -0.6, 0.6);
  const auto reason = graph.implausibleLoop(0, 29, wrong, tight);
  ASSERT_TRUE(reason);
  EXPECT_NE(reason->find("disagrees with the graph"), std::string::npos) << *reason;
  // The old gate alone (0.5 m + 10 %) lets it through; so does a loop that knows it is loose.
  EXPECT_FALSE(graph.implausibleLoop(0, 29, wrong));
  EXPECT_FALSE(graph.implausibleLoop(0, 29, wrong, Eigen::Matrix4d::Identity()));
  // Off: no check.
  config.consistency_chi2 = 0.0;
  PoseGraph unchecked(config);
  for (const StampedPose& p : circle.vio) unchecked.addNode(p.t, 1, p.isometry());
  EXPECT_FALSE(unchecked.implausibleLoop(0, 29, wrong, tight));
}

TEST(PoseGraph, WithoutALoopNothingMoves) {
  const DriftingCircle circle(30);
  PoseGraph graph;
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  EXPECT_FALSE(graph.optimize().optimised);
  for (NodeIndex i = 0; i < graph.size(); ++i) EXPECT_TRUE(graph.pose(i).isApprox(circle.vio[i].isometry(), 1e-12));
  // Each keyframe is tied to up to 4 predecessors: 0+1+2+3 + 4*(n-4) sequential edges.
  EXPECT_EQ(graph.edges().size(), static_cast<std::size_t>(6 + 4 * (30 - 4)));
}

TEST(PoseGraph, SequentialEdgesHoldTheVioRelativePoses) {
  const DriftingCircle circle(10);
  PoseGraph graph;
  for (const StampedPose& p : circle.vio) graph.addNode(p.t, 1, p.isometry());
  for (const PoseGraphEdge& e : graph.edges()) {
    const Eigen::Isometry3d T_ij = circle.vio[e.from].isometry().inverse() * circle.vio[e.to].isometry();
    EXPECT_LT((e.relative_position - T_ij.translation()).norm(), 1e-12);
    const double yaw_ij = yawPitchRoll(circle.vio[e.to].isometry().linear()).yaw -
                          yawPitchRoll(circle.vio[e.from].isometry().linear()).yaw;
    EXPECT_NEAR(e.relative_yaw, normalizeAngle(yaw_ij), 1e-12);
  }
}

TEST(PoseGraph, FixedMapNodesHoldTheGaugeAndStayPut) {
  // Session 0: a fixed map (the truth). Session 1: the same circle, seen by a VIO that started
  // in another frame and drifts; loop edges to the map at the start and the end.
  const DriftingCircle circle(60);
  PoseGraph graph;
  for (const StampedPose& p : circle.truth) graph.addNode(p.t, 0, p.isometry(), true);
  FourDofTransform offset;
  offset.yaw = 0.4;
  offset.translation = Eigen::Vector3d(2.0, -1.0, 0.3);
  for (const StampedPose& p : circle.vio) graph.addNode(p.t + 100'000'000'000, 1, offset.apply(p.isometry()));
  const NodeIndex run0 = 60;
  EXPECT_FALSE(graph.sessionAnchored(1));
  for (const NodeIndex k : {0u, 59u}) graph.addLoopEdge(k, run0 + k, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(graph.sessionAnchored(1));
  // Relocalise first (as the stage does), then optimise.
  graph.transformSession(1, FourDofTransform::between(graph.pose(run0), graph.pose(0)));
  const PoseGraphSummary summary = graph.optimize();
  ASSERT_TRUE(summary.optimised);
  EXPECT_EQ(summary.variable_nodes, 60);
  for (NodeIndex i = 0; i < 60; ++i) EXPECT_TRUE(graph.pose(i).isApprox(circle.truth[i].isometry(), 1e-12));
  // Both ends of the run now sit on the map.
  EXPECT_LT((graph.pose(run0).translation() - circle.truth[0].p).norm(), 0.02);
  EXPECT_LT((graph.pose(run0 + 59).translation() - circle.truth[59].p).norm(), 0.02);
}

TEST(PoseGraph, AdoptMovesKeyframesAddedDuringTheOptimisation) {
  const DriftingCircle circle;
  PoseGraph graph;
  const std::size_t n = circle.vio.size();
  for (std::size_t k = 0; k + 10 < n; ++k) graph.addNode(circle.vio[k].t, 1, circle.vio[k].isometry());
  graph.addLoopEdge(0, static_cast<NodeIndex>(n - 11),
                    circle.truth[0].isometry().inverse() * circle.truth[n - 11].isometry());
  PoseGraph snapshot = graph;
  // Ten more keyframes arrive while the copy is optimised.
  for (std::size_t k = n - 10; k < n; ++k) graph.addNode(circle.vio[k].t, 1, circle.vio[k].isometry());
  snapshot.optimize();
  graph.adopt(snapshot);
  for (NodeIndex i = 0; i < snapshot.size(); ++i) EXPECT_TRUE(graph.pose(i).isApprox(snapshot.pose(i), 1e-12));
  for (std::size_t k = n - 10; k < n; ++k) {
    const Eigen::Isometry3d expected = snapshot.drift(1).apply(circle.vio[k].isometry());
    EXPECT_LT((graph.pose(static_cast<NodeIndex>(k)).translation() - expected.translation()).norm(), 1e-9);
  }
}

// A path that laps a circle (24 keyframes a lap) with a loop edge from ~40 % of the keyframes
// of every lap after the first into an earlier lap: the long looping run's graph
// (docs/benchmarks.md, "A 30-minute looping run"), where sparse Cholesky fills in.
struct LappingGraph {
  std::vector<Eigen::Isometry3d> truth;
  PoseGraph graph;
  explicit LappingGraph(int keyframes, PoseGraphConfig config) : graph(config) {
    constexpr int kPerLap = 24;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    FourDofTransform drift;
    for (int k = 0; k < keyframes; ++k) {
      const Eigen::Isometry3d T = synthetic::circlePose(1.6, 2.0 * kPi * k / kPerLap);
      drift.yaw += 2e-4 * gauss(rng);
      drift.translation += Eigen::Vector3d(gauss(rng), gauss(rng), 0.3 * gauss(rng)) * 1e-3;
      truth.push_back(T);
      graph.addNode(k, 1, drift.apply(T));
      if (k >= kPerLap && u(rng) < 0.4) {
        const int candidate = k - kPerLap * (1 + static_cast<int>(u(rng) * (k / kPerLap)));
        graph.addLoopEdge(static_cast<NodeIndex>(candidate), static_cast<NodeIndex>(k),
                          truth[static_cast<std::size_t>(candidate)].inverse() * T);
      }
    }
  }
};

// The solver choice (PoseGraphConfig::linear_solver): conjugate gradients on a big loop-rich
// graph, Cholesky on a chain with one loop, and the two reach the same solution.
TEST(PoseGraph, ABigLoopRichGraphIsSolvedIterativelyToTheCholeskySolution) {
  using LinearSolver = PoseGraphConfig::LinearSolver;
  const auto solved = [](LinearSolver solver) {
    PoseGraphConfig config;
    config.linear_solver = solver;
    auto run = std::make_unique<LappingGraph>(1200, config);
    const PoseGraphSummary summary = run->graph.optimize();
    EXPECT_TRUE(summary.optimised);
    EXPECT_TRUE(summary.converged);
    return std::make_pair(std::move(run), summary);
  };
  const auto [automatic, auto_summary] = solved(LinearSolver::kAuto);
  const auto [cholesky, cholesky_summary] = solved(LinearSolver::kSparseCholesky);
  const auto [cg, cg_summary] = solved(LinearSolver::kConjugateGradients);
  EXPECT_GT(static_cast<double>(automatic->graph.loopEdgeCount()), 0.3 * 1200);
  EXPECT_TRUE(auto_summary.iterative) << "1,200 keyframes with a loop per 2.5 of them";
  EXPECT_FALSE(cholesky_summary.iterative);
  EXPECT_TRUE(cg_summary.iterative);
  double worst = 0.0, error = 0.0;
  for (NodeIndex i = 0; i < 1200; ++i) {
    worst = std::max({worst, (cg->graph.pose(i).translation() - cholesky->graph.pose(i).translation()).norm(),
                      (automatic->graph.pose(i).translation() - cholesky->graph.pose(i).translation()).norm()});
    error = std::max(error, (cholesky->graph.pose(i).translation() - cholesky->truth[i].translation()).norm());
  }
  // The solution is good to a few mm (the loops are exact, the VIO drifts ~1 mm per keyframe);
  // the solvers agree to a small part of that.
  EXPECT_LT(error, 0.05);
  EXPECT_LT(worst, 1e-3) << "CG and Cholesky solutions differ by " << worst << " m";
  EXPECT_NEAR(cg_summary.final_cost, cholesky_summary.final_cost, 1e-4 * cholesky_summary.final_cost);

  // A chain of 1,200 keyframes closed by one loop: Cholesky (conjugate gradients would need
  // many more steps, bench_loop BM_PoseGraphOptimize).
  const DriftingCircle circle(1200);
  PoseGraph chain;
  for (const StampedPose& p : circle.vio) chain.addNode(p.t, 1, p.isometry());
  chain.addLoopEdge(0, 1199, truthBetween(circle, 0, 1199));
  EXPECT_FALSE(chain.optimize().iterative);
}

TEST(AngleManifold, WrapsAndPassesCeresChecks) {
  const AngleManifold manifold;
  double x = kPi - 0.1;
  double delta = 0.3;
  double y = 0.0;
  manifold.Plus(&x, &delta, &y);
  EXPECT_NEAR(y, -kPi + 0.2, 1e-12);
  double back = 0.0;
  manifold.Minus(&y, &x, &back);
  EXPECT_NEAR(back, 0.3, 1e-12);
  // Ceres' own consistency checks (Plus/Minus inverse, Jacobians) at a few points.
  for (const double point : {0.0, 1.0, -3.0, 3.1}) {
    const Eigen::VectorXd xv = Eigen::VectorXd::Constant(1, point);
    const Eigen::VectorXd dv = Eigen::VectorXd::Constant(1, 0.01);
    const Eigen::VectorXd yv = Eigen::VectorXd::Constant(1, normalizeAngle(point + 0.2));
    EXPECT_THAT(manifold, ceres::XPlusZeroIsXAt(xv, 1e-12));
    EXPECT_THAT(manifold, ceres::XMinusXIsZeroAt(xv, 1e-12));
    EXPECT_THAT(manifold, ceres::MinusPlusIsIdentityAt(xv, dv, 1e-12));
    EXPECT_THAT(manifold, ceres::PlusMinusIsIdentityAt(xv, yv, 1e-12));
    EXPECT_THAT(manifold, ceres::HasCorrectPlusJacobianAt(xv, 1e-9));
    EXPECT_THAT(manifold, ceres::HasCorrectMinusJacobianAt(xv, 1e-9));
  }
}

}  // namespace
}  // namespace supervins::loop

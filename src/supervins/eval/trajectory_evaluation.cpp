#include "supervins/eval/trajectory_evaluation.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include <fmt/format.h>

namespace supervins::eval {

namespace {

// See EvaluationResult::alignment_spread_m.
double alignmentSpread(const std::vector<Eigen::Vector3d>& positions, AlignmentKind kind) {
  if (kind == AlignmentKind::kNone || positions.empty()) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : positions) mean += p;
  mean /= static_cast<double>(positions.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : positions) covariance += (p - mean) * (p - mean).transpose();
  covariance /= static_cast<double>(positions.size());
  if (kind == AlignmentKind::kPositionYaw) return std::sqrt(covariance(0, 0) + covariance(1, 1));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, solver.eigenvalues()(1)));  // ascending: (1) is the middle one
}

}  // namespace

EvaluationResult evaluateTrajectory(const Trajectory& ground_truth, const Trajectory& estimate,
                                    const EvaluationOptions& options) {
  EvaluationResult result;
  result.ground_truth_poses = ground_truth.size();
  result.estimate_poses = estimate.size();
  result.pairs = options.pair_by_index ? associateByIndex(ground_truth, estimate)
                                       : associateByTime(ground_truth, estimate, options.association);
  if (result.pairs.size() < 3) {
    throw std::invalid_argument(fmt::format(
        "only {} of {} estimate poses have a ground-truth pose within {} s (ground truth {} .. {} s, estimate {} .. {} "
        "s); check that both files use the same clock in seconds, or raise --max-dt",
        result.pairs.size(), estimate.size(), toSeconds(options.association.max_dt),
        formatSeconds(ground_truth.front().t), formatSeconds(ground_truth.back().t), formatSeconds(estimate.front().t),
        formatSeconds(estimate.back().t)));
  }

  std::vector<Eigen::Vector3d> est_positions;
  std::vector<Eigen::Vector3d> gt_positions;
  est_positions.reserve(result.pairs.size());
  gt_positions.reserve(result.pairs.size());
  for (const auto& [i, j] : result.pairs) {
    gt_positions.push_back(ground_truth[i].p);
    est_positions.push_back(estimate[j].p);
  }
  result.alignment = alignPositions(est_positions, gt_positions, options.alignment);

  result.ground_truth.reserve(result.pairs.size());
  result.estimate_aligned.reserve(result.pairs.size());
  for (const auto& [i, j] : result.pairs) {
    result.ground_truth.push_back(ground_truth[i]);
    StampedPose aligned = estimate[j];
    aligned.p = result.alignment.apply(estimate[j].p);
    aligned.q = result.alignment.apply(estimate[j].q);
    result.estimate_aligned.push_back(aligned);
  }
  for (std::size_t k = 1; k < result.ground_truth.size(); ++k)
    result.ground_truth_path_length_m += (result.ground_truth[k].p - result.ground_truth[k - 1].p).norm();

  result.ate = absoluteErrors(result.ground_truth, result.estimate_aligned);
  result.ate_translation = computeStatistics(result.ate.translation_m);
  result.ate_rotation = computeStatistics(result.ate.rotation_deg);
  result.alignment_spread_m = alignmentSpread(gt_positions, options.alignment);
  if (options.alignment != AlignmentKind::kNone) {
    result.alignment_rotation_uncertainty_deg =
        std::atan2(result.ate_translation.rmse, result.alignment_spread_m) * 180.0 / std::numbers::pi;
    result.alignment_rotation_undetermined =
        result.alignment_rotation_uncertainty_deg > kMaxAlignmentRotationUncertaintyDeg;
  }

  result.rpe = relativeErrors(result.ground_truth, result.estimate_aligned, options.rpe);
  if (!result.rpe.translation_m.empty()) {
    result.rpe_translation = computeStatistics(result.rpe.translation_m);
    result.rpe_rotation = computeStatistics(result.rpe.rotation_deg);
  }
  return result;
}

}  // namespace supervins::eval

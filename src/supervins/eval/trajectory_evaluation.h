#pragma once
// One evaluation of an estimated trajectory against ground truth: association, alignment,
// absolute trajectory error (ATE) and relative pose error (RPE). The `supervins eval` command,
// the benchmarks and the tests all go through this.

#include <optional>
#include <string>

#include "supervins/eval/alignment.h"
#include "supervins/eval/association.h"
#include "supervins/eval/error_statistics.h"
#include "supervins/eval/trajectory_metrics.h"

namespace supervins::eval {

struct EvaluationOptions {
  AlignmentKind alignment = AlignmentKind::kPositionYaw;
  AssociationOptions association;
  /// Pair poses by index instead of time (KITTI pose files carry no time stamps).
  bool pair_by_index = false;
  RpeOptions rpe;
  /// What the two trajectories are called in error messages (`supervins eval`: the files).
  std::string ground_truth_name = "the ground truth";
  std::string estimate_name = "the estimate";
};

struct EvaluationResult {
  std::size_t ground_truth_poses = 0;
  std::size_t estimate_poses = 0;
  IndexPairs pairs;
  Alignment alignment;
  /// The associated poses: ground truth, and the estimate after alignment.
  Trajectory ground_truth;
  Trajectory estimate_aligned;
  AbsoluteErrors ate;
  ErrorStatistics ate_translation;
  ErrorStatistics ate_rotation;
  RelativeErrors rpe;
  /// Absent when the trajectory is too short for one RPE pair at the chosen delta.
  std::optional<ErrorStatistics> rpe_translation;
  std::optional<ErrorStatistics> rpe_rotation;
  double ground_truth_path_length_m = 0.0;
  /// How far the ground truth spreads in the directions that fix the alignment's rotation [m],
  /// RMS per pose: sqrt(lambda_min(trace(S) I - S) / N) for se3/sim3 (the spread off the
  /// trajectory's main direction; a straight line does not fix the rotation about itself),
  /// sqrt((S_xx + S_yy) / N) for posyaw (the horizontal spread fixes the yaw); 0 for `none`.
  /// S = sum_i (p_i - mean)(p_i - mean)^T over the N associated ground-truth positions.
  double alignment_spread_m = 0.0;
  /// Per-axis standard deviation of the residuals after alignment [m]:
  /// sqrt(sum_i |r_i|^2 / (3 N - parameters)).
  double alignment_residual_sigma_m = 0.0;
  /// Over how many consecutive poses the residuals are correlated (their integrated
  /// autocorrelation time, 1 for independent residuals, up to N for pure drift): N / this is the
  /// number of independent poses' worth of information the fit has.
  double alignment_correlated_poses = 1.0;
  /// Standard deviation of the alignment's rotation [deg] about its worst-determined axis (yaw
  /// for posyaw), from the fit's conditioning: alignment_residual_sigma_m *
  /// sqrt(alignment_correlated_poses / N) / alignment_spread_m, derived in
  /// trajectory_evaluation.cpp. It falls with the number of independent poses: thousands of
  /// poses over metres fix the rotation to a fraction of a degree or a few degrees (drift) even
  /// at decimetres of ATE; a hover within millimetres leaves it arbitrary. Capped at 180.
  double alignment_rotation_uncertainty_deg = 0.0;
  /// alignment_rotation_uncertainty_deg > kMaxAlignmentRotationUncertaintyDeg: the rotation ATE
  /// after this alignment is not meaningful.
  bool alignment_rotation_undetermined = false;
};

/// Above this the evaluation warns that the rotation ATE is not meaningful [deg].
inline constexpr double kMaxAlignmentRotationUncertaintyDeg = 5.0;

/// Throws std::invalid_argument, naming options.estimate_name, when fewer than 3 poses associate
/// (with a hint about clocks) and when the result is not finite (coordinates too large to
/// square).
EvaluationResult evaluateTrajectory(const Trajectory& ground_truth, const Trajectory& estimate,
                                    const EvaluationOptions& options);

}  // namespace supervins::eval

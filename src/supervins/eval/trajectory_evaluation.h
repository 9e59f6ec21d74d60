#pragma once
// One evaluation of an estimated trajectory against ground truth: association, alignment,
// absolute trajectory error (ATE) and relative pose error (RPE). The `supervins eval` command,
// the benchmarks and the tests all go through this.

#include <optional>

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
};

/// Throws std::invalid_argument when too few poses associate (with a hint about clocks).
EvaluationResult evaluateTrajectory(const Trajectory& ground_truth, const Trajectory& estimate,
                                    const EvaluationOptions& options);

}  // namespace supervins::eval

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
  /// How far the ground truth spreads in the directions that fix the alignment's rotation [m]:
  /// the RMS horizontal distance from the centroid for posyaw (yaw needs one horizontal
  /// direction), the second principal spread for se3/sim3 (a rotation needs two non-parallel
  /// directions); 0 for `none`.
  double alignment_spread_m = 0.0;
  /// Rough uncertainty of the alignment's rotation [deg], atan(ATE rmse / spread): positions
  /// off by the rmse over a lever arm of the spread turn the fit by about that much. Large on a
  /// (nearly) stationary trajectory, where the rotation ATE after alignment is arbitrary.
  double alignment_rotation_uncertainty_deg = 0.0;
  /// alignment_rotation_uncertainty_deg > kMaxAlignmentRotationUncertaintyDeg.
  bool alignment_rotation_undetermined = false;
};

/// Above this the evaluation warns that the rotation ATE is not meaningful [deg].
inline constexpr double kMaxAlignmentRotationUncertaintyDeg = 5.0;

/// Throws std::invalid_argument when too few poses associate (with a hint about clocks).
EvaluationResult evaluateTrajectory(const Trajectory& ground_truth, const Trajectory& estimate,
                                    const EvaluationOptions& options);

}  // namespace supervins::eval

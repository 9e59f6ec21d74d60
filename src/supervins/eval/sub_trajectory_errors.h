#pragma once
// Relative error over sub-trajectories of given lengths, as rpg_trajectory_evaluation (Zhang &
// Scaramuzza, IROS 2018) and the KITTI odometry benchmark measure it: from every pose i, the
// sub-trajectory up to the first pose j at least `length` metres further along the ground
// truth's path; the error is the relative pose error of that pair,
// (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) (Q ground truth, P estimate): the end pose's error once the
// start is put on the ground truth. Every start pose gives one sample (the pairs overlap), so a
// boxplot per length shows how the error grows with distance.

#include <vector>

#include "supervins/common/pose.h"
#include "supervins/eval/svg_plot.h"

namespace supervins::eval {

struct SubTrajectoryErrors {
  double length_m = 0.0;
  std::vector<double> translation_m;
  std::vector<double> translation_percent;  ///< translation_m / length_m * 100
  std::vector<double> rotation_deg;
};

/// `ground_truth[k]` and `estimate[k]` are the same instant (associated; the estimate may be
/// aligned or not: the relative error does not depend on a global alignment). Empty series when
/// the path is shorter than `length_m`. Throws std::invalid_argument for lists of different
/// lengths or a length that is not positive.
SubTrajectoryErrors subTrajectoryErrors(const Trajectory& ground_truth, const Trajectory& estimate, double length_m);

/// rpg_trajectory_evaluation's default lengths: 10, 20, 30, 40 and 50 % of the path length,
/// each rounded to two significant digits; empty for a path of (nearly) zero length.
std::vector<double> defaultSubTrajectoryLengths(double path_length_m);

/// Quartiles (linear interpolation, as numpy) and whiskers at the most extreme values within
/// 1.5 interquartile ranges of the box (matplotlib's default). Throws for an empty series.
BoxValues boxValues(std::vector<double> values);

}  // namespace supervins::eval

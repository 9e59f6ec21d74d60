#pragma once
// Absolute and relative trajectory error on associated, already aligned pose lists.

#include <vector>

#include "supervins/common/pose.h"

namespace supervins::eval {

/// Per-pose absolute error: position distance [m] and rotation angle [deg].
struct AbsoluteErrors {
  std::vector<double> translation_m;
  std::vector<double> rotation_deg;
};

/// `ground_truth[i]` and `estimate[i]` are the same instant (after association and alignment).
AbsoluteErrors absoluteErrors(const Trajectory& ground_truth, const Trajectory& estimate);

enum class RpeUnit { kMeters, kFrames };

struct RpeOptions {
  double delta = 1.0;
  RpeUnit unit = RpeUnit::kMeters;
  /// Pick the pose pairs on the estimate's path (evo's default) or on the ground truth's.
  bool pairs_from_ground_truth = false;
};

/// Relative pose error over consecutive pose pairs `delta` apart, as evo's RPE: for a pair
/// (i, j) the error pose is (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), Q ground truth, P estimate; its
/// translation norm [m] and rotation angle [deg]. `first_index` holds i of each pair.
struct RelativeErrors {
  std::vector<double> translation_m;
  std::vector<double> rotation_deg;
  std::vector<std::size_t> first_index;
  std::vector<std::size_t> second_index;
};

RelativeErrors relativeErrors(const Trajectory& ground_truth, const Trajectory& estimate, const RpeOptions& options);

}  // namespace supervins::eval

#pragma once
// Time-stamp association of two trajectories, as the TUM RGB-D benchmark tools do it
// (associate.py): every pair closer than max_dt is a candidate, candidates are taken closest
// first, and each pose is used at most once. The result is sorted by ground-truth time.

#include <cstddef>
#include <utility>
#include <vector>

#include "supervins/common/pose.h"

namespace supervins::eval {

struct AssociationOptions {
  /// Pairs must be strictly closer than this (TUM tools' default 0.02 s).
  TimestampNs max_dt = 20'000'000;
  /// Added to the estimate's time stamps before matching.
  TimestampNs offset = 0;
};

/// Index pairs (ground-truth index, estimate index).
using IndexPairs = std::vector<std::pair<std::size_t, std::size_t>>;

/// Both trajectories must be sorted by time (the readers guarantee it).
IndexPairs associateByTime(const Trajectory& ground_truth, const Trajectory& estimate,
                           const AssociationOptions& options = {});

/// Pairs poses by index (KITTI files have no time stamps); uses the shorter length.
IndexPairs associateByIndex(const Trajectory& ground_truth, const Trajectory& estimate);

}  // namespace supervins::eval

#include "supervins/eval/association.h"

#include <algorithm>
#include <tuple>

namespace supervins::eval {

IndexPairs associateByTime(const Trajectory& ground_truth, const Trajectory& estimate,
                           const AssociationOptions& options) {
  // Candidates (|dt|, gt index, est index); sorting the tuple gives associate.py's order
  // (difference first, then the first and the second time stamp, which are sorted by index).
  std::vector<std::tuple<TimestampNs, std::size_t, std::size_t>> candidates;
  auto first = ground_truth.begin();
  for (std::size_t j = 0; j < estimate.size(); ++j) {
    const TimestampNs t = estimate[j].t + options.offset;
    // Ground-truth poses within (t - max_dt, t + max_dt).
    first = std::lower_bound(first, ground_truth.end(), t - options.max_dt + 1,
                             [](const StampedPose& pose, TimestampNs value) { return pose.t < value; });
    for (auto it = first; it != ground_truth.end() && it->t < t + options.max_dt; ++it) {
      const TimestampNs dt = it->t > t ? it->t - t : t - it->t;
      candidates.emplace_back(dt, static_cast<std::size_t>(it - ground_truth.begin()), j);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> gt_used(ground_truth.size(), false);
  std::vector<bool> est_used(estimate.size(), false);
  IndexPairs pairs;
  for (const auto& [dt, i, j] : candidates) {
    if (gt_used[i] || est_used[j]) continue;
    gt_used[i] = true;
    est_used[j] = true;
    pairs.emplace_back(i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

IndexPairs associateByIndex(const Trajectory& ground_truth, const Trajectory& estimate) {
  IndexPairs pairs;
  const std::size_t n = std::min(ground_truth.size(), estimate.size());
  pairs.reserve(n);
  for (std::size_t i = 0; i < n; ++i) pairs.emplace_back(i, i);
  return pairs;
}

}  // namespace supervins::eval

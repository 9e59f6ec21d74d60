#include "supervins/eval/sub_trajectory_errors.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "supervins/common/so3.h"

namespace supervins::eval {

SubTrajectoryErrors subTrajectoryErrors(const Trajectory& ground_truth, const Trajectory& estimate, double length_m) {
  if (ground_truth.size() != estimate.size()) throw std::invalid_argument("pose lists differ in length");
  if (!(length_m > 0.0)) throw std::invalid_argument("a sub-trajectory length must be positive");
  SubTrajectoryErrors errors;
  errors.length_m = length_m;
  const std::size_t n = ground_truth.size();
  // distance[k]: ground-truth path length from pose 0 to pose k.
  std::vector<double> distance(n, 0.0);
  for (std::size_t k = 1; k < n; ++k)
    distance[k] = distance[k - 1] + (ground_truth[k].p - ground_truth[k - 1].p).norm();
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    j = std::max(j, i);
    while (j < n && distance[j] - distance[i] < length_m) ++j;
    if (j == n) break;  // no later start reaches the length either
    const Eigen::Isometry3d gt_rel = ground_truth[i].isometry().inverse() * ground_truth[j].isometry();
    const Eigen::Isometry3d est_rel = estimate[i].isometry().inverse() * estimate[j].isometry();
    const Eigen::Isometry3d error = gt_rel.inverse() * est_rel;
    errors.translation_m.push_back(error.translation().norm());
    errors.translation_percent.push_back(100.0 * error.translation().norm() / length_m);
    errors.rotation_deg.push_back(so3::log(Eigen::Quaterniond(error.rotation())).norm() * 180.0 / M_PI);
  }
  return errors;
}

std::vector<double> defaultSubTrajectoryLengths(double path_length_m) {
  std::vector<double> lengths;
  if (!(path_length_m > 1e-6)) return lengths;
  for (const double fraction : {0.1, 0.2, 0.3, 0.4, 0.5}) {
    const double raw = fraction * path_length_m;
    const double unit = std::pow(10.0, std::floor(std::log10(raw)) - 1.0);
    const double rounded = std::round(raw / unit) * unit;
    if (lengths.empty() || rounded > lengths.back()) lengths.push_back(rounded);
  }
  return lengths;
}

BoxValues boxValues(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("boxValues: empty series");
  std::sort(values.begin(), values.end());
  const auto quantile = [&](double q) {
    const double position = q * static_cast<double>(values.size() - 1);
    const auto below = static_cast<std::size_t>(std::floor(position));
    const std::size_t above = std::min(below + 1, values.size() - 1);
    return values[below] + (position - static_cast<double>(below)) * (values[above] - values[below]);
  };
  BoxValues box;
  box.q1 = quantile(0.25);
  box.median = quantile(0.5);
  box.q3 = quantile(0.75);
  const double reach = 1.5 * (box.q3 - box.q1);
  box.whisker_low = *std::lower_bound(values.begin(), values.end(), box.q1 - reach);
  box.whisker_high = *(std::upper_bound(values.begin(), values.end(), box.q3 + reach) - 1);
  // With (nearly) no spread the nearest value inside can lie inside the box: whiskers end at it.
  box.whisker_low = std::min(box.whisker_low, box.q1);
  box.whisker_high = std::max(box.whisker_high, box.q3);
  return box;
}

}  // namespace supervins::eval

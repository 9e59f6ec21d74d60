#include "supervins/eval/trajectory_metrics.h"

#include <cmath>
#include <stdexcept>

#include "supervins/common/so3.h"

namespace supervins::eval {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Consecutive pairs whose path length reaches `delta` metres (evo's filter_pairs_by_path
// without all_pairs): a pose is kept each time the accumulated path reaches delta.
std::vector<std::size_t> idsByPath(const Trajectory& poses, double delta) {
  std::vector<std::size_t> ids;
  double path = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    path += (poses[i].p - poses[i - 1].p).norm();
    if (path >= delta) {
      ids.push_back(i);
      path = 0.0;
    }
  }
  return ids;
}

std::vector<std::size_t> idsByFrames(std::size_t count, std::size_t delta) {
  std::vector<std::size_t> ids;
  for (std::size_t i = 0; i < count; i += delta) ids.push_back(i);
  return ids;
}

}  // namespace

AbsoluteErrors absoluteErrors(const Trajectory& ground_truth, const Trajectory& estimate) {
  if (ground_truth.size() != estimate.size()) throw std::invalid_argument("pose lists differ in length");
  AbsoluteErrors errors;
  errors.translation_m.reserve(estimate.size());
  errors.rotation_deg.reserve(estimate.size());
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    errors.translation_m.push_back((estimate[i].p - ground_truth[i].p).norm());
    errors.rotation_deg.push_back(so3::angleBetween(ground_truth[i].q, estimate[i].q) * kRadToDeg);
  }
  return errors;
}

RelativeErrors relativeErrors(const Trajectory& ground_truth, const Trajectory& estimate, const RpeOptions& options) {
  if (ground_truth.size() != estimate.size()) throw std::invalid_argument("pose lists differ in length");
  if (!(options.delta > 0.0)) throw std::invalid_argument("RPE delta must be positive");
  std::vector<std::size_t> ids;
  if (options.unit == RpeUnit::kMeters) {
    ids = idsByPath(options.pairs_from_ground_truth ? ground_truth : estimate, options.delta);
  } else {
    if (options.delta != std::floor(options.delta))
      throw std::invalid_argument("RPE delta in frames must be an integer");
    ids = idsByFrames(estimate.size(), static_cast<std::size_t>(options.delta));
  }
  RelativeErrors errors;
  for (std::size_t k = 1; k < ids.size(); ++k) {
    const std::size_t i = ids[k - 1];
    const std::size_t j = ids[k];
    const Eigen::Isometry3d gt_rel = ground_truth[i].isometry().inverse() * ground_truth[j].isometry();
    const Eigen::Isometry3d est_rel = estimate[i].isometry().inverse() * estimate[j].isometry();
    const Eigen::Isometry3d error = gt_rel.inverse() * est_rel;
    errors.translation_m.push_back(error.translation().norm());
    errors.rotation_deg.push_back(so3::log(Eigen::Quaterniond(error.rotation())).norm() * kRadToDeg);
    errors.first_index.push_back(i);
    errors.second_index.push_back(j);
  }
  return errors;
}

}  // namespace supervins::eval

#include "supervins/loop/keyframe_thinning.h"

#include <numbers>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins::loop {

void KeyframeThinningConfig::validate() const {
  const auto non_negative = [](double value, const char* key) {
    if (!(value >= 0.0)) throw ConfigError("loop keyframe thinning", key, fmt::format("must be >= 0 (got {})", value));
  };
  non_negative(min_distance_m, "min_distance_m");
  non_negative(min_angle_deg, "min_angle_deg");
  non_negative(min_interval_s, "min_interval_s");
}

KeyframeThinning::KeyframeThinning(KeyframeThinningConfig config) : config_(config) { config_.validate(); }

bool KeyframeThinning::keep(const StampedPose& pose) {
  if (last_kept_) {
    if (toSeconds(pose.t - last_kept_->t) < config_.min_interval_s) return false;
    const double distance = (pose.p - last_kept_->p).norm();
    const double angle_deg = pose.q.angularDistance(last_kept_->q) * 180.0 / std::numbers::pi;
    if (distance < config_.min_distance_m && angle_deg < config_.min_angle_deg) return false;
  }
  last_kept_ = pose;
  return true;
}

}  // namespace supervins::loop

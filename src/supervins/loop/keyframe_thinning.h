#pragma once
// Which keyframes the pose graph keeps (VINS-Fusion's SKIP_DIS, with a time floor): the
// estimator makes ~10 keyframes per second, far more than place recognition needs and more
// than the loop extractor can describe on a small CPU. A keyframe is kept when it comes at
// least min_interval_s after the last kept one and is at least min_distance_m away from it or
// turned by at least min_angle_deg; hovering adds nothing, so the pose graph's memory grows
// with the places visited, not with time.

#include <optional>

#include "supervins/common/pose.h"

namespace supervins::loop {

struct KeyframeThinningConfig {
  double min_distance_m = 0.2;
  double min_angle_deg = 10.0;
  double min_interval_s = 0.25;
  /// Throws ConfigError naming the key for a negative (or NaN) threshold.
  void validate() const;
};

class KeyframeThinning {
 public:
  explicit KeyframeThinning(KeyframeThinningConfig config = {});
  /// Whether to keep the keyframe with this pose (pose.t its time); a kept one becomes the
  /// reference for the next. The first is always kept.
  bool keep(const StampedPose& pose);
  const KeyframeThinningConfig& config() const { return config_; }

 private:
  KeyframeThinningConfig config_;
  std::optional<StampedPose> last_kept_;
};

}  // namespace supervins::loop

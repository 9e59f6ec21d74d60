#pragma once
// One line per camera frame of a run, for the report's time series (tracked features,
// landmarks, per-stage milliseconds, latency, the estimator's status). Small and fixed-size:
// the run reserves one per frame up front, so recording costs no allocation per frame.

#include <array>
#include <cstdint>

#include "supervins/common/time.h"
#include "supervins/estimator/estimator_update.h"

namespace supervins {

struct FrameRecord {
  TimestampNs t = 0;  ///< camera time stamp
  /// The estimator's status after this frame (kInitialising when it never saw the frame).
  EstimatorStatus status = EstimatorStatus::kInitialising;
  /// Handed to the estimator (false: `freq` throttled it, the front end alone ran).
  bool estimated = false;
  bool keyframe = false;       ///< kept as a keyframe by the estimator's parallax test
  bool has_pose = false;       ///< the estimator gave a pose for it
  std::int32_t features = 0;   ///< front-end features in the left image
  std::int32_t landmarks = 0;  ///< of them, with a triangulated landmark in the estimator
  float image_load_ms = 0.0f;
  float frontend_ms = 0.0f;   ///< FeatureTracker::track
  float estimator_ms = 0.0f;  ///< the whole addFeatureFrame call
  float latency_ms = 0.0f;    ///< from the start of the image load to the estimate
  /// The estimator's velocity [m/s, world] and IMU biases [m/s^2, rad/s] for the frame (zero
  /// without a pose): `run --states`, for bias and drift plots against the ground truth.
  std::array<float, 3> velocity{}, accel_bias{}, gyro_bias{};
};

}  // namespace supervins

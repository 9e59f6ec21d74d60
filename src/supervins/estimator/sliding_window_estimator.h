#pragma once
// The VINS-Fusion-class back end: IMU pre-integration between frames, a sliding window of
// keyframes solved with Ceres (IMU factors, inverse-depth reprojection factors, a
// marginalisation prior), monocular or stereo visual-inertial initialisation, failure detection
// and re-initialisation.
//
// A plain synchronous class: the caller feeds IMU samples and feature frames in time order and
// gets one EstimatorUpdate back per frame. Nothing runs in the background, so a test can drive
// it deterministically; a pipeline puts it behind a queue.

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/estimator_update.h"
#include "supervins/types/feature_frame.h"
#include "supervins/io/sensor_data.h"

namespace supervins {

/// The marginalisation prior as it stands, for tests and diagnostics: its information
/// H* = J^T J (tangent coordinates: a pose block is (dp, dtheta) with right perturbations) and
/// what each of its blocks is, with the values it was linearised at.
struct PriorInspection {
  enum class Kind { kPose, kSpeedBias, kExtrinsic, kTimeOffset, kOther };
  struct Block {
    Kind kind = Kind::kOther;
    int index = -1;          ///< window slot (pose, speed-bias) or camera (extrinsic)
    int tangent_offset = 0;  ///< first row / column of the block in `information`
    int tangent_size = 0;
    Eigen::VectorXd x0;  ///< pose [p, q(x, y, z, w)], speed-bias [v, ba, bg], td [s]
  };
  Eigen::MatrixXd information;
  std::vector<Block> blocks;
};

class SlidingWindowEstimator {
 public:
  /// Validates the config (throws ConfigError naming the key).
  explicit SlidingWindowEstimator(const EstimatorConfig& config);
  ~SlidingWindowEstimator();
  SlidingWindowEstimator(SlidingWindowEstimator&&) noexcept;
  SlidingWindowEstimator& operator=(SlidingWindowEstimator&&) noexcept;
  SlidingWindowEstimator(const SlidingWindowEstimator&) = delete;
  SlidingWindowEstimator& operator=(const SlidingWindowEstimator&) = delete;

  /// A sample that no working IMU produces (non-finite, beyond acc_max / gyr_max, or not after
  /// the previous one) is dropped and counted in EstimatorUpdate::faults; the hole it leaves is
  /// treated like any gap in the stream (EstimatorImuFaultConfig). Feed every sample up to (at
  /// least) a frame's time stamp + td before that frame:
  /// the estimator integrates up to the frame time, interpolating between the two samples
  /// around it, and holds the last sample when the stream ends early. Ignored when use_imu is
  /// false.
  void addImu(const ImuSample& sample);

  /// Processes one frame: pre-integrates the IMU up to it, adds its features, initialises or
  /// solves the window, marginalises, and reports the newest state. Frame times must increase
  /// (InputError otherwise).
  EstimatorUpdate addFeatureFrame(const FeatureFrame& frame);
  /// The same, writing into `update` so that its buffers (the window copy) are reused.
  void addFeatureFrame(const FeatureFrame& frame, EstimatorUpdate& update);

  /// Forgets everything (state, window, IMU buffer) and starts initialising again.
  void reset();

  const EstimatorConfig& config() const;

  /// The current marginalisation prior (empty `blocks` before the first one).
  PriorInspection inspectPrior() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace supervins

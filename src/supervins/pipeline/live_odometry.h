#pragma once
// The pipeline fed live, one message at a time, as a ROS node (apps/node/) feeds it: IMU samples
// and camera images in, an estimate per frame out. The same stages as a run on a dataset (the
// front end by name, EstimatorStage, optionally LoopStage), driven by pushes instead of a
// DatasetSource::Stream. ROS-free, so that it is tested without ROS and its header compiles as
// C++17 (the node's ROS 1 headers need it).
//
// Threads: addImu()/addImage() are called from the message callbacks and never wait for the
// processing (stereo pairs are formed there); one worker thread tracks and estimates, and runs
// loop closure in its own thread of control (LoopStage's deterministic mode: the keyframe images
// it reads are held by this class, not by a dataset). Inputs are bounded:
//  - frames waiting for the worker: at most `frame_queue_capacity`; a frame arriving at a full
//    queue replaces the oldest waiting one, which is dropped and counted, so that the estimate
//    stays current when the machine falls behind (frames, not IMU samples, are what cost time);
//  - IMU samples waiting: at most `imu_buffer_capacity` (seconds of IMU); beyond, the oldest
//    are dropped and counted (the estimator then sees a gap, which it handles);
//  - images waiting for their stereo partner: a few, dropped and counted when none arrives.
// The callbacks run in the worker thread.

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "supervins/common/pose.h"
#include "supervins/config/vins_config.h"
#include "supervins/estimator/estimator_update.h"
#include "supervins/io/sensor_data.h"
#include "supervins/loop/keyframe_thinning.h"

namespace supervins {

struct LiveOdometryOptions {
  /// Front end by name (tracker_factory.h).
  std::string frontend = "klt";
  /// Frames (stereo pairs) waiting for the worker at most; see the file comment.
  std::size_t frame_queue_capacity = 2;
  /// IMU samples waiting for the worker at most (20 s at 200 Hz).
  std::size_t imu_buffer_capacity = 4000;
  /// Left and right images taken within this are a stereo pair [ns].
  TimestampNs stereo_tolerance_ns = 1'000'000;
  /// Loop closure (LoopStage) on the keyframes leaving the window.
  bool loop_closure = false;
  std::string loop_vocabulary;  ///< empty: the shipped one (models/)
  std::string loop_extractor = "superpoint";
  std::string loop_weights;  ///< empty: the shipped SuperPoint weights
  int loop_features = 600;   ///< keypoints per keyframe, as `run`'s default
  /// Describe loop keyframes with the learned front end's own keypoints and descriptors (when
  /// they are in the vocabulary's descriptor space: no second network pass), as `run
  /// --loop-describe frontend`; off, or with KLT: the loop extractor runs on each keyframe.
  bool loop_frontend_features = true;
  /// Loop keyframe thinning, as `run --loop-min-*`.
  loop::KeyframeThinningConfig loop_thinning;
  /// Draw the tracked features on each left image (on_tracked's image).
  bool draw_tracks = true;
  /// The estimator's wall-clock solve budgets lifted and one solver thread (as
  /// `run --deterministic`), so that the estimate does not depend on the machine's load; tests.
  bool unlimited_solve_time = false;
  /// Seconds between progress lines (spdlog); <= 0: none.
  double progress_interval_s = 5.0;
};

/// What the worker reports after each estimated frame.
struct LiveEstimate {
  EstimatorUpdate update;  ///< status, pose (has_pose), velocity, biases, extrinsics, window
  /// The pose moved by loop closure's latest correction (loop closure on and a pose).
  std::optional<StampedPose> loop_corrected;
  /// The window's landmarks in world coordinates, one per landmark.
  std::vector<Eigen::Vector3d> landmarks;
};

/// Running totals, for the node's log and tests.
struct LiveCounts {
  std::size_t imu_received = 0;
  std::size_t imu_out_of_order = 0;  ///< not later than the previous sample: dropped
  std::size_t imu_overflow = 0;      ///< dropped: the worker was imu_buffer_capacity behind
  std::size_t images_received[2] = {0, 0};
  std::size_t images_out_of_order = 0;  ///< not later than the previous image of its camera
  std::size_t images_unpaired = 0;      ///< stereo: no partner within the tolerance
  std::size_t images_bad = 0;           ///< wrong size or type for the calibration
  std::size_t frames_queued = 0;        ///< frames (pairs) handed to the worker
  std::size_t frames_dropped = 0;       ///< of those, dropped because the worker was behind
  std::size_t frames_processed = 0;     ///< tracked by the front end
  std::size_t frames_estimated = 0;     ///< estimator updates
  std::size_t max_frames_waiting = 0;   ///< the queue's high-water mark
  /// Loop keyframes described from the front end's features / by running the loop extractor.
  std::size_t loop_keyframes_from_frontend = 0;
  std::size_t loop_keyframes_extracted = 0;
};

class LiveOdometry {
 public:
  using EstimateCallback = std::function<void(const LiveEstimate&)>;
  /// Time stamp and the left image with the tracked features drawn (BGR).
  using TrackedCallback = std::function<void(TimestampNs, const cv::Mat&)>;

  /// Stereo when config.estimator.num_cameras is 2. Throws ConfigError/InputError (a front end
  /// or vocabulary that cannot be loaded).
  LiveOdometry(const VinsConfig& config, const LiveOdometryOptions& options, EstimateCallback on_estimate,
               TrackedCallback on_tracked = {});
  ~LiveOdometry();
  LiveOdometry(const LiveOdometry&) = delete;
  LiveOdometry& operator=(const LiveOdometry&) = delete;

  bool isStereo() const;
  /// Thread-safe; returns at once.
  void addImu(const ImuSample& sample);
  /// `camera` 0 (left) or 1 (right); `grey` 8-bit (owned by the call from now on). Thread-safe;
  /// returns at once.
  void addImage(int camera, TimestampNs t, cv::Mat grey);
  /// Stops taking input, processes the frames still queued and joins the worker. Idempotent.
  /// Rethrows an error the worker met.
  void finish();

  LiveCounts counts() const;
  /// The worker stopped on an error (finish() rethrows it; the error was logged when it happened).
  bool failed() const;
  /// The estimated trajectory so far (T_world_body at each estimated frame with a pose), and
  /// its loop-corrected version (the VIO one without loop closure). Call after finish() for
  /// the final versions.
  Trajectory trajectory() const;
  Trajectory loopCorrectedTrajectory() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace supervins

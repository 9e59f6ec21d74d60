#pragma once
// The whole odometry run on a dataset: Source -> Frontend -> Estimator, producing the body
// trajectory, what happened on the way (initialisation, tracking loss, re-initialisation) and
// per-stage timings.
//
// Two ways to run the same stages:
//  - threaded (default): the source and the front end run in their own thread and hand each
//    frame's features, with the IMU samples up to it, through a bounded queue to the estimator
//    (the caller's thread). The queue is the only shared state.
//  - deterministic: the same stages called in order in one thread, so that every run gives the
//    same trajectory (the front end and the estimator have no other source of randomness).

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "supervins/common/pose.h"
#include "supervins/config/vins_config.h"
#include "supervins/estimator/estimator_update.h"
#include "supervins/frontend/feature_tracker.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/pipeline/frame_feature_ring.h"
#include "supervins/pipeline/frame_record.h"
#include "supervins/pipeline/timing_series.h"
#include "supervins/pipeline/track_snapshots.h"

namespace supervins {

struct PipelineOptions {
  /// Front end by name (tracker_factory.h).
  std::string frontend = "klt";
  /// One thread, stages in order, and the estimator's wall-clock solve budgets lifted (only
  /// the iteration caps bound a solve): the same trajectory on every run, whatever the load.
  bool deterministic = false;
  /// Frames the front end may run ahead of the estimator in threaded mode. Small: a frame in
  /// the queue is latency, and 4 absorb the estimator's slow frames (initialisation).
  std::size_t queue_capacity = 4;
  /// Stop after this many camera frames; 0 runs the whole dataset.
  std::size_t max_frames = 0;
  /// Wall-clock seconds between progress lines (spdlog info); <= 0 prints none.
  double progress_interval_s = 2.0;
  /// Fewer front-end features than this is reported as the front end losing track (and again
  /// when it recovers). 0 disables the report.
  int min_features_warning = 20;
  /// Called in the estimator's thread after every estimator update (loop closure watches the
  /// window through it); must be quick. Empty: nothing is called.
  std::function<void(const EstimatorUpdate&)> on_estimator_update;
  /// Where a learned front end puts what its network computed on each cam0 frame (loop
  /// closure describes keyframes with it: LoopStage::frameFeatures()). Null, or a tracker
  /// without a network (KLT): nothing is kept.
  std::shared_ptr<FrameFeatureRing> frame_features;
  /// Keypoints per frame in frame_features: the tracker's own, then the next strongest of the
  /// same network pass up to this many (0: its own only).
  int frame_feature_keypoints = 0;
  /// Keep the tracks of a few frames (evenly spaced and the worst moments) for the run report
  /// (track_snapshots.h). Off: nothing is kept.
  bool track_snapshots = false;
  /// Wraps the front end the run asks for (e.g. TruthTrackTracker, truth_tracks.h); empty: none.
  std::function<std::unique_ptr<FeatureTracker>(std::unique_ptr<FeatureTracker>, const TrackerCameras&)>
      wrap_tracker;
};

/// Something worth telling the user, at camera time t.
struct RunEvent {
  TimestampNs t = 0;
  std::string what;
  bool is_failure = false;  ///< tracking lost (estimator failure or a starved front end)
};

struct StageTimings {
  TimingSeries image_load;       ///< decoding the frame's images
  TimingSeries front_end;        ///< FeatureTracker::track
  TimingSeries preintegration;   ///< estimator: IMU integration up to the frame
  TimingSeries initialisation;   ///< estimator: SfM / alignment tries (frames that tried)
  TimingSeries optimisation;     ///< estimator: window solve (frames that solved)
  TimingSeries marginalisation;  ///< estimator: prior and window slide (frames that slid)
  TimingSeries estimator_total;  ///< estimator: the whole addFeatureFrame call
  TimingSeries latency;          ///< from the start of a frame's image load to its estimate
};

/// Input a run could not use, and why (the run went on without it).
struct SkippedInput {
  std::size_t images_missing = 0;      ///< listed in data.csv, no file (skipped when the dataset opened)
  std::size_t images_undecodable = 0;  ///< frames skipped: an image that cannot be decoded
  std::size_t images_not_8bit = 0;     ///< ... an image that is not 8-bit
  std::size_t images_wrong_size = 0;   ///< ... an image whose size is not the calibration's
  std::vector<std::string> image_problems;  ///< the first few, with the file
  EstimatorFaultCounts imu;            ///< IMU samples dropped, gaps bridged or restarted
};

struct RunResult {
  /// T_world_body (IMU frame) at each estimated frame's camera time stamp: the tracked poses
  /// and, while re-initialising after a failure, the dead-reckoned ones (trajectory_status).
  Trajectory trajectory;
  /// The status of each pose of `trajectory`: kTracking or kReinitialising (lost).
  std::vector<EstimatorStatus> trajectory_status;
  /// Camera time spent lost (re-initialising) after the first initialisation [s], and the
  /// camera time from the first initialisation to the last frame [s].
  double lost_seconds = 0.0;
  double seconds_since_initialised = 0.0;
  SkippedInput skipped;
  std::size_t frames_tracked = 0;    ///< camera frames the front end processed
  std::size_t frames_estimated = 0;  ///< frames handed to the estimator (after `freq`)
  std::optional<TimestampNs> first_frame_t;
  std::optional<TimestampNs> initialised_t;  ///< first frame with a pose
  int failures = 0;                          ///< times the estimator lost tracking
  int reinitialisations = 0;                 ///< times it recovered
  int frontend_losses = 0;                   ///< times the front end fell below min_features_warning
  EstimatorStatus final_status = EstimatorStatus::kInitialising;
  std::vector<RunEvent> events;
  /// One per tracked camera frame, in order (frame_record.h).
  std::vector<FrameRecord> frames;
  /// With PipelineOptions::track_snapshots: the frames picked for the report, in time order.
  std::vector<TrackSnapshot> snapshots;
  StageTimings timings;
  double wall_seconds = 0.0;
  bool stereo = false;
  std::string frontend;
};

/// Runs the configured system on `dataset`. Throws InputError/ConfigError for bad input (also
/// when raised inside the front-end thread).
RunResult runVioPipeline(const DatasetSource& dataset, const VinsConfig& config, const PipelineOptions& options);

}  // namespace supervins

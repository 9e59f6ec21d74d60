#pragma once
// The back end of a run: feeds the front end's IMU samples and feature frames to the
// estimator in the order it needs them, collects the trajectory and the timings, and reports
// what happens (progress, initialisation, tracking lost, re-initialised).

#include <chrono>
#include <deque>
#include <optional>

#include "supervins/estimator/sliding_window_estimator.h"
#include "supervins/pipeline/frontend_stage.h"
#include "supervins/pipeline/vio_pipeline.h"

namespace supervins {

class EstimatorStage {
 public:
  EstimatorStage(const EstimatorConfig& config, const PipelineOptions& options, std::size_t total_frames);

  /// Feeds one front-end output. A frame is processed once the IMU has reached its time plus
  /// the current time offset td, which may take the next output's samples.
  void consume(FrontendOutput&& output);
  /// Processes the frames still waiting (the stream has ended).
  void finish();

  RunResult& result() { return result_; }

 private:
  struct PendingFrame {
    FeatureFrame frame;
    std::chrono::steady_clock::time_point started;
    std::size_t record = 0;  ///< its index in result_.frames
  };

  void processReadyFrames(bool flush);
  void process(PendingFrame& pending);
  void report(const EstimatorUpdate& update);
  void noteFrontend(const FrontendOutput& output);
  void noteSkippedImages(const FrontendOutput& output);
  void printProgress(bool force);

  SlidingWindowEstimator estimator_;
  PipelineOptions options_;
  std::size_t total_frames_;
  bool use_imu_;
  double td_seconds_;
  std::optional<TimestampNs> last_imu_t_;
  std::optional<TimestampNs> last_estimated_t_;
  std::deque<PendingFrame> pending_;
  EstimatorUpdate update_;
  EstimatorStatus status_ = EstimatorStatus::kInitialising;
  int last_num_features_ = 0;
  int last_landmarks_ = 0;
  bool frontend_starved_ = false;
  RunResult result_;
  std::optional<TrackSnapshotSelector> snapshots_;

  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_progress_;
  std::size_t frames_at_last_progress_ = 0;
};

}  // namespace supervins

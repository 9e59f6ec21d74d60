#include "supervins/pipeline/estimator_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace supervins {

namespace {

double secondsBetween(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

EstimatorStage::EstimatorStage(const EstimatorConfig& config, const PipelineOptions& options, std::size_t total_frames)
    : estimator_(config),
      options_(options),
      total_frames_(total_frames),
      use_imu_(config.use_imu),
      td_seconds_(config.td),
      start_(std::chrono::steady_clock::now()),
      last_progress_(start_) {
  // One record per frame, reserved here: recording a frame never allocates.
  result_.frames.reserve(total_frames);
  if (options.track_snapshots) snapshots_.emplace(total_frames);
}

void EstimatorStage::consume(FrontendOutput&& output) {
  noteSkippedImages(output);
  for (const ImuSample& sample : output.imu) {
    estimator_.addImu(sample);
    last_imu_t_ = sample.t;
  }
  if (output.tracked) {
    ++result_.frames_tracked;
    if (!result_.first_frame_t) result_.first_frame_t = output.t;
    result_.timings.image_load.add(output.image_load_ms);
    result_.timings.front_end.add(output.track_ms);
    FrameRecord& record = result_.frames.emplace_back();
    record.t = output.t;
    record.status = status_;
    record.features = output.num_features;
    record.image_load_ms = static_cast<float>(output.image_load_ms);
    record.frontend_ms = static_cast<float>(output.track_ms);
    noteFrontend(output);
  }
  if (output.frame)
    pending_.push_back(PendingFrame{std::move(*output.frame), output.started, result_.frames.size() - 1});
  processReadyFrames(false);
}

void EstimatorStage::finish() {
  processReadyFrames(true);
  if (snapshots_) result_.snapshots = snapshots_->snapshots();
  printProgress(true);
}

void EstimatorStage::processReadyFrames(bool flush) {
  while (!pending_.empty()) {
    const TimestampNs needed = pending_.front().frame.t + fromSeconds(std::max(td_seconds_, 0.0));
    // The estimator interpolates the IMU at the frame time, so it needs a sample at or after it.
    const bool imu_ready = !use_imu_ || (last_imu_t_ && *last_imu_t_ >= needed);
    if (!imu_ready && !flush) return;
    process(pending_.front());
    pending_.pop_front();
  }
}

void EstimatorStage::process(PendingFrame& pending) {
  estimator_.addFeatureFrame(pending.frame, update_);
  ++result_.frames_estimated;
  StageTimings& timings = result_.timings;
  timings.estimator_total.add(update_.timings.total_ms);
  timings.preintegration.add(update_.timings.preintegration_ms);
  if (update_.timings.initialisation_ms > 0.0) timings.initialisation.add(update_.timings.initialisation_ms);
  if (update_.timings.optimisation_ms > 0.0) timings.optimisation.add(update_.timings.optimisation_ms);
  if (update_.timings.marginalisation_ms > 0.0) timings.marginalisation.add(update_.timings.marginalisation_ms);
  const double latency_ms = secondsBetween(pending.started, std::chrono::steady_clock::now()) * 1e3;
  timings.latency.add(latency_ms);
  td_seconds_ = update_.td;
  last_landmarks_ = update_.num_tracked_landmarks;
  report(update_);
  if (options_.on_estimator_update) options_.on_estimator_update(update_);
  if (result_.initialised_t && last_estimated_t_) {
    const double dt = toSeconds(update_.t - *last_estimated_t_);
    result_.seconds_since_initialised += dt;
    if (update_.status != EstimatorStatus::kTracking) result_.lost_seconds += dt;
  }
  last_estimated_t_ = update_.t;
  if (update_.has_pose) {
    StampedPose pose = update_.T_world_body;
    pose.t = update_.t;
    result_.trajectory.push_back(pose);
    result_.trajectory_status.push_back(update_.status);
    if (!result_.initialised_t) result_.initialised_t = update_.t;
  }
  result_.skipped.imu = update_.faults;
  result_.final_status = update_.status;
  FrameRecord& record = result_.frames[pending.record];
  record.status = update_.status;
  record.estimated = true;
  record.keyframe = update_.is_keyframe;
  record.has_pose = update_.has_pose;
  record.landmarks = update_.num_tracked_landmarks;
  record.estimator_ms = static_cast<float>(update_.timings.total_ms);
  record.latency_ms = static_cast<float>(latency_ms);
  if (update_.has_pose) {
    for (int i = 0; i < 3; ++i) {
      record.velocity[i] = static_cast<float>(update_.velocity[i]);
      record.accel_bias[i] = static_cast<float>(update_.accel_bias[i]);
      record.gyro_bias[i] = static_cast<float>(update_.gyro_bias[i]);
    }
  }
  if (snapshots_) snapshots_->observe(pending.frame, record, pending.record);
  printProgress(false);
}

void EstimatorStage::report(const EstimatorUpdate& update) {
  const double t_rel = result_.first_frame_t ? toSeconds(update.t - *result_.first_frame_t) : 0.0;
  const EstimatorStatus previous = status_;
  status_ = update.status;
  auto add = [&](std::string what, bool failure) {
    if (failure) {
      spdlog::warn("t={:.2f} s: {}", t_rel, what);
    } else {
      spdlog::info("t={:.2f} s: {}", t_rel, what);
    }
    result_.events.push_back(RunEvent{update.t, std::move(what), failure});
  };
  const std::string detail = update.event.empty() ? "" : ": " + update.event;
  if (previous != EstimatorStatus::kReinitialising && status_ == EstimatorStatus::kReinitialising) {
    ++result_.failures;
    add("tracking lost, re-initialising" + detail, true);
  } else if (previous == EstimatorStatus::kReinitialising && status_ == EstimatorStatus::kTracking) {
    ++result_.reinitialisations;
    add("re-initialised" + detail, false);
  } else if (previous == EstimatorStatus::kInitialising && status_ == EstimatorStatus::kTracking) {
    add(fmt::format("initialised after {:.2f} s of data{}", t_rel, detail), false);
  } else if (status_ == EstimatorStatus::kTracking && !update.event.empty()) {
    add(update.event, false);
  } else if (!update.event.empty()) {
    // Initialisation attempts report on every frame until one succeeds: detail, not news.
    spdlog::debug("t={:.2f} s: {}", t_rel, update.event);
  }
}

void EstimatorStage::noteSkippedImages(const FrontendOutput& output) {
  SkippedInput& s = result_.skipped;
  s.images_undecodable += static_cast<std::size_t>(output.images_undecodable);
  s.images_not_8bit += static_cast<std::size_t>(output.images_not_8bit);
  s.images_wrong_size += static_cast<std::size_t>(output.images_wrong_size);
  constexpr std::size_t kLogged = 5;
  for (const std::string& problem : output.image_problems) {
    if (s.image_problems.size() < kLogged) {
      spdlog::warn("{}; frame skipped", problem);
      s.image_problems.push_back(problem);
    }
  }
}

void EstimatorStage::noteFrontend(const FrontendOutput& output) {
  last_num_features_ = output.num_features;
  if (options_.min_features_warning <= 0) return;
  const double t_rel = toSeconds(output.t - *result_.first_frame_t);
  if (!frontend_starved_ && result_.frames_tracked > 1 && output.num_features < options_.min_features_warning) {
    frontend_starved_ = true;
    ++result_.frontend_losses;
    std::string what = fmt::format("front end lost track: {} features (fewer than {})", output.num_features,
                                   options_.min_features_warning);
    spdlog::warn("t={:.2f} s: {}", t_rel, what);
    result_.events.push_back(RunEvent{output.t, std::move(what), true});
  } else if (frontend_starved_ && output.num_features >= options_.min_features_warning) {
    frontend_starved_ = false;
    std::string what = fmt::format("front end recovered: {} features", output.num_features);
    spdlog::info("t={:.2f} s: {}", t_rel, what);
    result_.events.push_back(RunEvent{output.t, std::move(what), false});
  }
}

void EstimatorStage::printProgress(bool force) {
  if (options_.progress_interval_s <= 0.0) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = secondsBetween(last_progress_, now);
  if (!force && since < options_.progress_interval_s) return;
  const std::size_t done = result_.frames_tracked;
  const double hz = since > 0.0 ? static_cast<double>(done - frames_at_last_progress_) / since : 0.0;
  // A live run (LiveOdometry) does not know its total: 0.
  const std::string total = total_frames_ > 0 ? fmt::format("/{}", total_frames_) : std::string();
  spdlog::info("frames {}{}  {:.1f} Hz  {}  features {}  landmarks {}", done, total, hz, toString(status_),
               last_num_features_, last_landmarks_);
  last_progress_ = now;
  frames_at_last_progress_ = done;
}

}  // namespace supervins

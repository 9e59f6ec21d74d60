#include "supervins/pipeline/live_odometry.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <unordered_map>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/error.h"
#include "supervins/io/dataset_source.h"
#include "supervins/loop/shipped_models.h"
#include "supervins/pipeline/tracker_cameras.h"
#include "supervins/pipeline/estimator_stage.h"
#include "supervins/pipeline/frontend_stage.h"
#include "supervins/pipeline/loop_stage.h"
#include "supervins/pipeline/tracker_factory.h"

namespace supervins {

namespace {

using Clock = std::chrono::steady_clock;

/// Images waiting for their stereo partner, per camera, at most.
constexpr std::size_t kMaxWaitingForPartner = 4;

EstimatorConfig liveEstimatorConfig(const EstimatorConfig& config, bool unlimited) {
  // Unlimited as a --deterministic run: iteration caps only, one solver thread.
  EstimatorConfig c = unlimited ? config.withoutTimeBudgets() : config;
  c.report_window = true;  // landmarks for the node, keyframes for loop closure
  return c;
}

/// The recent left images, for loop closure: LoopStage reads a keyframe's image when the
/// keyframe leaves the window. Holds the frames still in the window (and newer), no more.
class LiveFrameStore : public DatasetSource {
 public:
  explicit LiveFrameStore(const VinsConfig& config)
      : cam0_(config.cameras.at(0)),
        window_frames_(static_cast<std::size_t>(std::max(config.estimator.window_size, 0)) + 1) {}

  void add(TimestampNs t, const cv::Mat& left) {
    CameraFrameRef frame;
    frame.t = t;
    frame.index = next_index_++;
    frame.left = fmt::format("live:cam0@{}", formatSeconds(t));
    frames_.push_back(std::move(frame));
    images_[t] = left;
  }
  /// Forgets the frames older than the update's that the window does not hold (window_times:
  /// while initialising too, when `update.window` is empty, since any of them may become a loop
  /// keyframe); an update that names none (a failure) keeps the newest frames, as many as the
  /// window holds (LoopStage keeps the front end's features the same way).
  void keep(const EstimatorUpdate& update) {
    if (update.window_times.empty()) {
      if (frames_.size() <= window_frames_) return;
      const auto first_kept = frames_.end() - static_cast<std::ptrdiff_t>(window_frames_);
      for (auto it = frames_.begin(); it != first_kept; ++it) images_.erase(it->t);
      frames_.erase(frames_.begin(), first_kept);
      return;
    }
    const std::vector<TimestampNs>& held = update.window_times;  // sorted, oldest first
    const auto gone = [&](const CameraFrameRef& f) {
      return f.t < update.t && !std::binary_search(held.begin(), held.end(), f.t);
    };
    for (const CameraFrameRef& f : frames_)
      if (gone(f)) images_.erase(f.t);
    frames_.erase(std::remove_if(frames_.begin(), frames_.end(), gone), frames_.end());
  }

  std::string name() const override { return "live"; }
  const CameraCalibration& cam0() const override { return cam0_; }
  const std::optional<CameraCalibration>& cam1() const override { return no_cam1_; }
  const ImuCalibration& imuCalibration() const override { return imu_; }
  bool shipsCalibration() const override { return false; }
  const std::vector<CameraFrameRef>& frames() const override { return frames_; }
  const std::vector<ImuSample>& imu() const override { return no_imu_; }
  std::size_t missingImages() const override { return 0; }
  const std::optional<std::vector<GroundTruthState>>& groundTruth() const override { return no_ground_truth_; }
  LoadedImage tryLoadFrameImage(const CameraFrameRef& frame, int camera,
                                const CameraCalibration& calibration) const override {
    const auto it = images_.find(frame.t);
    if (camera != 0 || it == images_.end()) {
      LoadedImage out;
      out.fault = ImageFault::kUndecodable;
      out.message = "the image is no longer held";
      return out;
    }
    return checkGreyImage(it->second, calibration, "the calibration");
  }

 private:
  CameraCalibration cam0_;
  std::optional<CameraCalibration> no_cam1_;
  ImuCalibration imu_;
  std::vector<CameraFrameRef> frames_;
  std::map<TimestampNs, cv::Mat> images_;
  std::vector<ImuSample> no_imu_;
  std::optional<std::vector<GroundTruthState>> no_ground_truth_;
  std::size_t next_index_ = 0;
  std::size_t window_frames_;  ///< frames the estimator's window holds (window_size + 1)
};

struct StampedImage {
  TimestampNs t = 0;
  cv::Mat image;
};

struct LiveFrame {
  TimestampNs t = 0;
  cv::Mat left;
  cv::Mat right;
};

// VINS-Fusion's colours: red for a new feature, towards blue the longer it has been tracked.
cv::Scalar trackColour(int length) {
  const double a = std::min(1.0, static_cast<double>(length) / 20.0);
  return cv::Scalar(255.0 * a, 0.0, 255.0 * (1.0 - a));
}

}  // namespace

struct LiveOdometry::Impl {
  VinsConfig config;
  LiveOdometryOptions options;
  bool stereo = false;
  EstimateCallback on_estimate;
  TrackedCallback on_tracked;

  // Shared between the callers and the worker.
  mutable std::mutex mutex;
  std::condition_variable wake;
  std::deque<LiveFrame> frames;
  std::vector<ImuSample> imu;
  std::deque<StampedImage> waiting[2];
  std::optional<TimestampNs> last_imu_t;
  std::optional<TimestampNs> last_image_t[2];
  LiveCounts counts;
  bool stopping = false;
  bool finished = false;
  std::exception_ptr worker_error;

  mutable std::mutex trajectory_mutex;
  Trajectory trajectory;

  // Worker state.
  std::unique_ptr<FeatureTracker> tracker;
  std::unique_ptr<EstimatorStage> estimator;
  std::unique_ptr<LiveFrameStore> store;
  std::unique_ptr<LoopStage> loop;
  /// The learned front end's per-frame features for the loop stage (null: it extracts).
  std::shared_ptr<FrameFeatureRing> frame_features;
  TimestampNs min_period_ns = 0;
  std::optional<TimestampNs> last_forwarded;
  std::unordered_map<FeatureId, int> track_lengths;
  std::size_t bad_images_logged = 0;
  std::thread worker;

  void pushFrame(LiveFrame frame);  // with `mutex` held
  void pairStereo();                // with `mutex` held
  void run();
  void process(LiveFrame& frame, std::vector<ImuSample>&& imu_batch);
  bool usable(const cv::Mat& image, const CameraCalibration& calibration, int camera, TimestampNs t);
  cv::Mat drawTracks(const cv::Mat& left, const FeatureFrame& frame);
  void onUpdate(const EstimatorUpdate& update);
};

void LiveOdometry::Impl::pushFrame(LiveFrame frame) {
  if (frames.size() >= options.frame_queue_capacity) {
    frames.pop_front();
    ++counts.frames_dropped;
  }
  frames.push_back(std::move(frame));
  ++counts.frames_queued;
  counts.max_frames_waiting = std::max(counts.max_frames_waiting, frames.size());
  wake.notify_one();
}

void LiveOdometry::Impl::pairStereo() {
  while (!waiting[0].empty() && !waiting[1].empty()) {
    StampedImage& l = waiting[0].front();
    StampedImage& r = waiting[1].front();
    if (std::llabs(l.t - r.t) <= options.stereo_tolerance_ns) {
      pushFrame(LiveFrame{l.t, std::move(l.image), std::move(r.image)});
      waiting[0].pop_front();
      waiting[1].pop_front();
    } else {
      waiting[l.t < r.t ? 0 : 1].pop_front();  // the older one will never get a partner
      ++counts.images_unpaired;
    }
  }
  for (auto& w : waiting) {
    while (w.size() > kMaxWaitingForPartner) {
      w.pop_front();
      ++counts.images_unpaired;
    }
  }
}

bool LiveOdometry::Impl::usable(const cv::Mat& image, const CameraCalibration& calibration, int camera, TimestampNs t) {
  if (image.type() == CV_8UC1 && image.cols == calibration.width && image.rows == calibration.height) return true;
  ++counts.images_bad;
  constexpr std::size_t kLogged = 5;
  if (bad_images_logged++ < kLogged)
    spdlog::warn(
        "live: cam{} image at {} s is {}x{} type {}, but the calibration gives {}x{} 8-bit grey; frame "
        "skipped",
        camera, formatSeconds(t), image.cols, image.rows, image.type(), calibration.width, calibration.height);
  return false;
}

cv::Mat LiveOdometry::Impl::drawTracks(const cv::Mat& left, const FeatureFrame& frame) {
  cv::Mat out;
  cv::cvtColor(left, out, cv::COLOR_GRAY2BGR);
  std::unordered_map<FeatureId, int> lengths;
  lengths.reserve(frame.observations.size());
  for (const FeatureObservation& o : frame.observations) {
    if (o.camera != 0) continue;
    const auto it = track_lengths.find(o.id);
    const int length = it == track_lengths.end() ? 1 : it->second + 1;
    lengths[o.id] = length;
    cv::circle(out, cv::Point2d(o.uv.x(), o.uv.y()), 2, trackColour(length), 2);
  }
  track_lengths = std::move(lengths);
  return out;
}

void LiveOdometry::Impl::onUpdate(const EstimatorUpdate& update) {
  if (loop) loop->observe(update);
  LiveEstimate estimate;
  estimate.update = update;
  std::set<FeatureId> seen;
  for (const WindowKeyframe& k : update.window)
    for (const WindowLandmarkObservation& l : k.landmarks)
      if (seen.insert(l.id).second) estimate.landmarks.push_back(l.p_world);
  if (update.has_pose) {
    StampedPose pose = update.T_world_body;
    pose.t = update.t;
    {
      std::lock_guard lock(trajectory_mutex);
      trajectory.push_back(pose);
    }
    if (loop) estimate.loop_corrected = loop->correctedTrajectory({pose}).front();
  }
  if (store) store->keep(update);
  {
    std::lock_guard lock(mutex);
    ++counts.frames_estimated;
  }
  if (on_estimate) on_estimate(estimate);
}

void LiveOdometry::Impl::process(LiveFrame& frame, std::vector<ImuSample>&& imu_batch) {
  FrontendOutput out;
  out.imu = std::move(imu_batch);
  out.started = Clock::now();
  const bool pair = stereo && !frame.right.empty();
  if (!usable(frame.left, config.cameras[0], 0, frame.t) ||
      (pair && !usable(frame.right, config.cameras[1], 1, frame.t))) {
    estimator->consume(std::move(out));  // the IMU goes on without the frame
    return;
  }
  StereoImages images;
  images.t = frame.t;
  images.left = frame.left;
  if (pair) images.right = frame.right;
  const auto track_start = Clock::now();
  FeatureFrame features = tracker->track(images);
  out.track_ms = std::chrono::duration<double, std::milli>(Clock::now() - track_start).count();
  out.t = frame.t;
  out.tracked = true;
  out.stats = tracker->lastStats();
  for (const auto& o : features.observations) out.num_features += o.camera == 0 ? 1 : 0;
  if (on_tracked && options.draw_tracks) on_tracked(frame.t, drawTracks(frame.left, features));
  if (!last_forwarded || frame.t - *last_forwarded >= min_period_ns) {
    last_forwarded = frame.t;
    out.frame = std::move(features);
    // Only a frame the estimator gets can become a loop keyframe: the store and the ring hold
    // those (their bounds count the estimator's frames, not the camera's, with `freq`).
    if (store) store->add(frame.t, frame.left);
    if (frame_features) {
      if (const FrameFeatures* kept = tracker->frameFeatures()) frame_features->put(*kept);
    }
  }
  {
    std::lock_guard lock(mutex);
    ++counts.frames_processed;
  }
  estimator->consume(std::move(out));
}

void LiveOdometry::Impl::run() {
  try {
    while (true) {
      LiveFrame frame;
      std::vector<ImuSample> imu_batch;
      {
        std::unique_lock lock(mutex);
        wake.wait(lock, [&] { return !frames.empty() || stopping; });
        if (frames.empty()) break;  // stopping, and nothing left
        frame = std::move(frames.front());
        frames.pop_front();
        // Every sample received so far: the estimator buffers those past the frame time.
        imu_batch.swap(imu);
      }
      process(frame, std::move(imu_batch));
    }
    FrontendOutput rest;
    {
      std::lock_guard lock(mutex);
      rest.imu.swap(imu);
    }
    estimator->consume(std::move(rest));
    estimator->finish();
    if (loop) loop->finish();
  } catch (const std::exception& e) {
    spdlog::error("live: the worker stopped: {}", e.what());
    std::lock_guard lock(mutex);
    worker_error = std::current_exception();
    stopping = true;
  } catch (...) {
    spdlog::error("live: the worker stopped on an unknown error");
    std::lock_guard lock(mutex);
    worker_error = std::current_exception();
    stopping = true;
  }
}

LiveOdometry::LiveOdometry(const VinsConfig& config, const LiveOdometryOptions& options, EstimateCallback on_estimate,
                           TrackedCallback on_tracked)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.config = config;
  d.options = options;
  d.options.frame_queue_capacity = std::max<std::size_t>(1, options.frame_queue_capacity);
  d.stereo = config.estimator.num_cameras == 2;
  if (config.cameras.size() != static_cast<std::size_t>(config.estimator.num_cameras))
    throw ConfigError(config.path.string(), "num_of_cam", "one calibration per camera is required");
  d.on_estimate = std::move(on_estimate);
  d.on_tracked = std::move(on_tracked);
  d.tracker = makeFeatureTracker(options.frontend, config.frontend, trackerCameras(config, d.stereo));
  PipelineOptions pipeline;
  pipeline.frontend = options.frontend;
  pipeline.progress_interval_s = options.progress_interval_s;
  pipeline.on_estimator_update = [&d](const EstimatorUpdate& update) { d.onUpdate(update); };
  d.estimator = std::make_unique<EstimatorStage>(liveEstimatorConfig(config.estimator, options.unlimited_solve_time),
                                                 pipeline, 0);
  if (config.freq > 0.0) d.min_period_ns = static_cast<TimestampNs>(std::llround(0.9 * 1e9 / config.freq));
  if (options.loop_closure) {
    d.store = std::make_unique<LiveFrameStore>(config);
    LoopStageOptions loop_options;
    loop_options.vocabulary = options.loop_vocabulary.empty() ? loop::shippedVocabularyPath()
                                                      : std::filesystem::path(options.loop_vocabulary);
    loop_options.extractor.name = options.loop_extractor;
    loop_options.extractor.weights = options.loop_weights.empty() && options.loop_extractor == "superpoint"
                                 ? loop::shippedSuperPointWeightsPath()
                                 : std::filesystem::path(options.loop_weights);
    loop_options.extractor.max_features = options.loop_features;
    loop_options.use_frontend_features = options.loop_frontend_features;
    loop_options.thinning = options.loop_thinning;
    // In the worker's thread: the images it reads are the store's, which only this thread touches.
    loop_options.deterministic = true;
    d.loop = std::make_unique<LoopStage>(*d.store, config, loop_options);
    // As a run does (vio_pipeline.cpp): the tracker keeps each frame's features, the same keypoint
    // budget as the loop extractor's, when it has a network; KLT has none.
    if (auto ring = d.loop->frameFeatures(); ring && d.tracker->keepFrameFeatures(options.loop_features))
      d.frame_features = std::move(ring);
  }
  d.worker = std::thread([&d] { d.run(); });
}

LiveOdometry::~LiveOdometry() {
  try {
    finish();
  } catch (const std::exception& e) {
    spdlog::error("live: {}", e.what());
  }
}

bool LiveOdometry::isStereo() const {
  return impl_->stereo;
}

void LiveOdometry::addImu(const ImuSample& sample) {
  Impl& d = *impl_;
  std::lock_guard lock(d.mutex);
  if (d.stopping) return;
  ++d.counts.imu_received;
  if (d.last_imu_t && sample.t <= *d.last_imu_t) {
    ++d.counts.imu_out_of_order;
    return;
  }
  d.last_imu_t = sample.t;
  if (d.imu.size() >= d.options.imu_buffer_capacity) {
    d.imu.erase(d.imu.begin());
    ++d.counts.imu_overflow;
  }
  d.imu.push_back(sample);
}

void LiveOdometry::addImage(int camera, TimestampNs t, cv::Mat grey) {
  Impl& d = *impl_;
  if (camera != 0 && camera != 1) throw std::invalid_argument("LiveOdometry::addImage: camera must be 0 or 1");
  std::lock_guard lock(d.mutex);
  if (d.stopping) return;
  ++d.counts.images_received[camera];
  auto& last = d.last_image_t[camera];
  if (last && t <= *last) {
    ++d.counts.images_out_of_order;
    return;
  }
  last = t;
  if (!d.stereo) {
    if (camera == 0) d.pushFrame(LiveFrame{t, std::move(grey), cv::Mat()});
    return;
  }
  d.waiting[camera].push_back(StampedImage{t, std::move(grey)});
  d.pairStereo();
}

void LiveOdometry::finish() {
  Impl& d = *impl_;
  {
    std::lock_guard lock(d.mutex);
    if (d.finished) return;
    d.finished = true;
    d.stopping = true;
  }
  d.wake.notify_all();
  if (d.worker.joinable()) d.worker.join();
  if (d.worker_error) std::rethrow_exception(d.worker_error);
}

LiveCounts LiveOdometry::counts() const {
  LiveCounts c;
  {
    std::lock_guard lock(impl_->mutex);
    c = impl_->counts;
  }
  if (impl_->loop) {  // atomics of the stage, written by the worker
    c.loop_keyframes_from_frontend = impl_->loop->describedFromFrontend();
    c.loop_keyframes_extracted = impl_->loop->extracted();
  }
  return c;
}

bool LiveOdometry::failed() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->worker_error != nullptr;
}

Trajectory LiveOdometry::trajectory() const {
  std::lock_guard lock(impl_->trajectory_mutex);
  return impl_->trajectory;
}

Trajectory LiveOdometry::loopCorrectedTrajectory() const {
  const Trajectory vio = trajectory();
  if (!impl_->loop || !impl_->finished) return vio;
  return impl_->loop->correctedTrajectory(vio);
}

}  // namespace supervins

#include "supervins/pipeline/frontend_stage.h"

#include <cmath>
#include <stdexcept>

namespace supervins {

namespace {

double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// A frame is forwarded when at least 90 % of the period 1/freq has passed since the last
// forwarded one, so that a 20 Hz camera with freq 10 forwards every second frame despite
// jitter in the time stamps.
TimestampNs minPeriod(double freq) {
  if (freq <= 0.0) return 0;
  return static_cast<TimestampNs>(std::llround(0.9 * 1e9 / freq));
}

}  // namespace

FrontendStage::FrontendStage(const EurocDataset& dataset, std::vector<CameraCalibration> cameras,
                             std::unique_ptr<FeatureTracker> tracker, bool stereo, double freq, std::size_t max_frames)
    : dataset_(dataset),
      cameras_(std::move(cameras)),
      tracker_(std::move(tracker)),
      stereo_(stereo),
      min_period_ns_(minPeriod(freq)),
      max_frames_(max_frames),
      stream_(dataset.stream()) {
  if (!tracker_) throw std::invalid_argument("FrontendStage: a tracker is required");
  if (cameras_.empty() || (stereo_ && cameras_.size() < 2))
    throw std::invalid_argument("FrontendStage: one calibration per camera is required");
}

std::optional<FrontendOutput> FrontendStage::next() {
  if (finished_) return std::nullopt;
  FrontendOutput out;
  while (true) {
    std::optional<SensorEvent> event;
    if (max_frames_ == 0 || frames_ < max_frames_) event = stream_.next();
    if (!event) {
      // End of the data (or of the frames asked for): hand on the IMU samples that are left, so
      // that the estimator can still process the last frame (it needs IMU past the frame time).
      finished_ = true;
      if (max_frames_ != 0 && frames_ >= max_frames_) {
        // A few samples beyond the last frame, as a complete dataset would provide.
        while (auto more = stream_.next()) {
          if (const auto* imu = std::get_if<ImuSample>(&*more)) {
            out.imu.push_back(*imu);
            if (out.imu.size() >= 20) break;
          } else {
            break;
          }
        }
      }
      return out;
    }
    if (const auto* imu = std::get_if<ImuSample>(&*event)) {
      out.imu.push_back(*imu);
      continue;
    }
    const auto& ref = std::get<CameraFrameRef>(*event);
    ++frames_;
    out.started = std::chrono::steady_clock::now();
    StereoImages images;
    images.t = ref.t;
    images.left = dataset_.loadImage(ref.left, cameras_[0]);
    if (stereo_ && ref.right) images.right = dataset_.loadImage(*ref.right, cameras_[1]);
    out.image_load_ms = millisecondsSince(out.started);

    const auto track_start = std::chrono::steady_clock::now();
    FeatureFrame frame = tracker_->track(images);
    out.track_ms = millisecondsSince(track_start);
    out.t = ref.t;
    out.tracked = true;
    out.stats = tracker_->lastStats();
    for (const auto& o : frame.observations) out.num_features += o.camera == 0 ? 1 : 0;
    if (!last_forwarded_ || ref.t - *last_forwarded_ >= min_period_ns_) {
      last_forwarded_ = ref.t;
      out.frame = std::move(frame);
    }
    return out;
  }
}

}  // namespace supervins

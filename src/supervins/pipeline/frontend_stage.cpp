#include "supervins/pipeline/frontend_stage.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "supervins/common/error.h"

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

FrontendStage::FrontendStage(const DatasetSource& dataset, std::vector<CameraCalibration> cameras,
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

bool FrontendStage::shareFrameFeatures(std::shared_ptr<FrameFeatureRing> ring, int max_keypoints) {
  if (!ring || !tracker_->keepFrameFeatures(max_keypoints)) return false;
  frame_features_ = std::move(ring);
  return true;
}

bool FrontendStage::load(const CameraFrameRef& frame, int camera, cv::Mat& image, FrontendOutput& out) {
  const std::filesystem::path& path = camera == 0 ? frame.left : *frame.right;
  LoadedImage loaded = dataset_.tryLoadFrameImage(frame, camera, cameras_[static_cast<std::size_t>(camera)]);
  if (loaded.fault != ImageFault::kNone && !any_image_loaded_ && ++bad_before_first_good_ >= kBadFramesMeaningBadInput) {
    // Not a fault of a few frames: the calibration or the dataset is wrong. Say so, naming a file.
    throw InputError(path.string(), 0,
                     fmt::format("{} (and every image before it: check the dataset and the calibration)",
                                 loaded.message));
  }
  switch (loaded.fault) {
    case ImageFault::kNone:
      image = std::move(loaded.image);
      any_image_loaded_ = true;
      return true;
    case ImageFault::kUndecodable:
      ++out.images_undecodable;
      break;
    case ImageFault::kNot8Bit:
      ++out.images_not_8bit;
      break;
    case ImageFault::kWrongSize:
      ++out.images_wrong_size;
      break;
  }
  constexpr std::size_t kProblemsKept = 5;
  if (out.image_problems.size() < kProblemsKept) out.image_problems.push_back(path.string() + ": " + loaded.message);
  return false;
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
    // A frame with an image that cannot be used is skipped, like a frame whose file is missing;
    // its IMU samples go on with the next frame.
    if (!load(ref, 0, images.left, out)) continue;
    if (stereo_ && ref.right && !load(ref, 1, images.right, out)) continue;
    out.image_load_ms = millisecondsSince(out.started);

    const auto track_start = std::chrono::steady_clock::now();
    FeatureFrame frame = tracker_->track(images);
    if (frame_features_) {
      if (const FrameFeatures* features = tracker_->frameFeatures()) frame_features_->put(*features);
    }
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

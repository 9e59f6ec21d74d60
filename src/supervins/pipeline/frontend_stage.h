#pragma once
// The source and the front end of a run: walks the dataset in time order, decodes each frame's
// images, tracks them, and hands on one FrontendOutput per camera frame carrying the IMU
// samples that came before it. The value FrontendOutput is the arrow Frontend -> Estimator.

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "supervins/frontend/feature_tracker.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/pipeline/frame_feature_ring.h"

namespace supervins {

struct FrontendOutput {
  /// IMU samples since the previous output, in time order (after the last frame: the rest).
  std::vector<ImuSample> imu;
  /// The tracked features; absent when `freq` throttles this frame (or after the last frame).
  std::optional<FeatureFrame> frame;
  /// Camera time stamp of the tracked frame (0 after the last frame).
  TimestampNs t = 0;
  bool tracked = false;  ///< a camera frame was processed (false only for the final flush)
  TrackingStats stats;
  int num_features = 0;  ///< features in the left image
  double image_load_ms = 0.0;
  double track_ms = 0.0;
  /// Frames skipped since the previous output because an image could not be used (decoded,
  /// 8-bit, the calibration's size), by reason; the first few with the file and the problem.
  int images_undecodable = 0, images_not_8bit = 0, images_wrong_size = 0;
  std::vector<std::string> image_problems;
  std::chrono::steady_clock::time_point started;
};

class FrontendStage {
 public:
  /// `stereo`: decode and track cam1 too. `cameras` are the config's calibrations (the images
  /// are checked against them). `freq` [Hz]: forward at most this many frames per second to the
  /// estimator (0 = all). `max_frames` = 0: the whole dataset.
  FrontendStage(const DatasetSource& dataset, std::vector<CameraCalibration> cameras,
                std::unique_ptr<FeatureTracker> tracker, bool stereo, double freq, std::size_t max_frames);

  /// The next frame's output, or the final flush of remaining IMU samples, or nullopt when the
  /// stream is done.
  std::optional<FrontendOutput> next();

  const FeatureTracker& tracker() const { return *tracker_; }

  /// Puts what the tracker's network computes on each cam0 frame into `ring` (before the frame
  /// is handed on), for loop closure, with up to `max_keypoints` keypoints (0: the tracker's
  /// own). Returns false, and puts nothing, when the tracker has no network (KLT).
  bool shareFrameFeatures(std::shared_ptr<FrameFeatureRing> ring, int max_keypoints);

 private:
  /// Decodes camera `camera`'s image of `frame` into `image`; false (and counted in `out`) when
  /// it cannot be used.
  bool load(const CameraFrameRef& frame, int camera, cv::Mat& image, FrontendOutput& out);

  /// Images that cannot be used before any that can: that many is a wrong dataset or
  /// calibration (an InputError), not a fault of a few frames.
  static constexpr int kBadFramesMeaningBadInput = 3;
  bool any_image_loaded_ = false;
  int bad_before_first_good_ = 0;

  const DatasetSource& dataset_;
  std::vector<CameraCalibration> cameras_;
  std::unique_ptr<FeatureTracker> tracker_;
  bool stereo_;
  TimestampNs min_period_ns_;
  std::size_t max_frames_;
  DatasetSource::Stream stream_;
  std::size_t frames_ = 0;
  std::optional<TimestampNs> last_forwarded_;
  bool finished_ = false;
  std::shared_ptr<FrameFeatureRing> frame_features_;
};

}  // namespace supervins

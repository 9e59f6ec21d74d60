#pragma once
// An EuRoC/ASL dataset folder (`<root>/mav0/{cam0,cam1,imu0,state_groundtruth_estimate0}`) as
// a time-ordered stream of IMU samples and camera frames.
//
// Everything except the images is read and checked when the dataset is opened, so that bad
// input fails before a run starts, with the file and line. Faults that real datasets have and
// where skipping is right (a listed frame whose image file is missing, a cam1 frame without a
// cam0 partner) are skipped with one warning that gives the count.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/sensor_data.h"
#include "supervins/io/trajectory_io.h"

namespace supervins {

struct EurocDatasetOptions {
  /// Ground truth to use instead of state_groundtruth_estimate0/data.csv (EuRoC CSV or TUM).
  std::optional<std::filesystem::path> ground_truth_file;
  /// Read cam1 when present (stereo). Off: monocular even if cam1 exists.
  bool use_cam1 = true;
  /// Require imu0/. Off: a camera-only folder (real images with ground truth but no IMU, e.g.
  /// ../shared/data/real/euroc_MH05_clip_10s) opens with no IMU samples and a default
  /// ImuCalibration; imu0/ is still read when it is there.
  bool require_imu = true;
};

/// Why an image could not be used (EurocDataset::tryLoadImage).
enum class ImageFault { kNone, kUndecodable, kNot8Bit, kWrongSize };
const char* toString(ImageFault fault);

struct LoadedImage {
  cv::Mat image;  ///< grey, 8-bit, the calibration's size; empty when `fault` is set
  ImageFault fault = ImageFault::kNone;
  std::string message;  ///< what is wrong with the file, for the log
};

class EurocDataset {
 public:
  /// `root` is the folder that holds mav0/ (or mav0 itself). Throws InputError/ConfigError.
  explicit EurocDataset(const std::filesystem::path& root, const EurocDatasetOptions& options = {});

  const std::filesystem::path& root() const { return mav0_; }
  bool isStereo() const { return cam1_.has_value(); }
  const CameraCalibration& cam0() const { return cam0_; }
  const std::optional<CameraCalibration>& cam1() const { return cam1_; }
  const ImuCalibration& imuCalibration() const { return imu_calibration_; }

  const std::vector<CameraFrameRef>& frames() const { return frames_; }
  const std::vector<ImuSample>& imu() const { return imu_; }
  /// Frames listed in cam0/cam1 data.csv whose image file is missing (skipped).
  std::size_t missingImages() const { return missing_images_; }
  /// Ground truth in the body (IMU) frame, when the dataset has it.
  const std::optional<std::vector<GroundTruthState>>& groundTruth() const { return ground_truth_; }

  /// Decodes a grey image and checks it against the calibration's resolution. Throws InputError
  /// naming the file when it cannot be decoded or has the wrong size.
  cv::Mat loadImage(const std::filesystem::path& path, const CameraCalibration& calibration) const;
  /// The same without throwing: a run skips a bad frame as it skips a missing one.
  LoadedImage tryLoadImage(const std::filesystem::path& path, const CameraCalibration& calibration) const;

  /// All IMU samples and frames merged in time order; at equal stamps IMU comes first, so that
  /// a consumer has the IMU up to a frame's time when the frame arrives.
  class Stream {
   public:
    explicit Stream(const EurocDataset& dataset) : dataset_(dataset) {}
    std::optional<SensorEvent> next();

   private:
    const EurocDataset& dataset_;
    std::size_t imu_index_ = 0;
    std::size_t frame_index_ = 0;
  };
  Stream stream() const { return Stream(*this); }

 private:
  std::filesystem::path mav0_;
  CameraCalibration cam0_;
  std::optional<CameraCalibration> cam1_;
  ImuCalibration imu_calibration_;
  std::vector<CameraFrameRef> frames_;
  std::vector<ImuSample> imu_;
  std::size_t missing_images_ = 0;
  std::optional<std::vector<GroundTruthState>> ground_truth_;
};

}  // namespace supervins

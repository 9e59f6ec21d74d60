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

#include "supervins/io/dataset_source.h"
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

class EurocDataset : public DatasetSource {
 public:
  /// `root` is the folder that holds mav0/ (or mav0 itself). Throws InputError/ConfigError.
  explicit EurocDataset(const std::filesystem::path& root, const EurocDatasetOptions& options = {});

  const std::filesystem::path& root() const { return mav0_; }
  std::string name() const override { return mav0_.string(); }
  const CameraCalibration& cam0() const override { return cam0_; }
  const std::optional<CameraCalibration>& cam1() const override { return cam1_; }
  const ImuCalibration& imuCalibration() const override { return imu_calibration_; }
  bool shipsCalibration() const override { return true; }

  const std::vector<CameraFrameRef>& frames() const override { return frames_; }
  const std::vector<ImuSample>& imu() const override { return imu_; }
  /// Frames listed in cam0/cam1 data.csv whose image file is missing (skipped).
  std::size_t missingImages() const override { return missing_images_; }
  /// Ground truth in the body (IMU) frame, when the dataset has it.
  const std::optional<std::vector<GroundTruthState>>& groundTruth() const override { return ground_truth_; }

  /// Decodes a grey image and checks it against the calibration's resolution. Throws InputError
  /// naming the file when it cannot be decoded or has the wrong size.
  cv::Mat loadImage(const std::filesystem::path& path, const CameraCalibration& calibration) const;
  /// The same without throwing: a run skips a bad frame as it skips a missing one.
  LoadedImage tryLoadImage(const std::filesystem::path& path, const CameraCalibration& calibration) const;
  /// DatasetSource: the frame's left or right image file.
  LoadedImage tryLoadFrameImage(const CameraFrameRef& frame, int camera,
                                const CameraCalibration& calibration) const override;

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

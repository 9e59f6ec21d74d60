#pragma once
// `supervins convert`: an EuRoC/ASL folder into a ROS 1 bag with EuRoC's own topic names and
// types (so that simulated sequences can be played into any ROS system, VINS-Fusion included),
// and a bag back into a folder (so that the folder tools read bags).
//
// Folder -> bag writes, in time order with bag time = header stamp:
//   /imu0             sensor_msgs/Imu     (orientation_covariance[0] = -1: no orientation)
//   /cam0/image_raw   sensor_msgs/Image   mono8, frame_id cam0
//   /cam1/image_raw   sensor_msgs/Image   mono8, frame_id cam1, stamped as its cam0 partner
//   /supervins/calibration/{cam0,cam1,imu0}  std_msgs/String: each sensor.yaml verbatim
//   /supervins/ground_truth  geometry_msgs/TransformStamped world -> imu0 (the body pose)
// and its run (`run --bag`) is the folder's run: the same frames, samples and calibration, so in
// --deterministic mode the same trajectory to the last digit (tests/bag/).
//
// Bag -> folder writes mav0/{cam0,cam1}/data.csv + data/<t>.png, imu0/data.csv, the sensor.yaml
// files (the bag's own, or made from the calibration given) and state_groundtruth_estimate0
// (pose columns; velocity and biases 0) when the bag has ground truth.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>

#include "supervins/bag/bag_dataset.h"
#include "supervins/io/euroc_dataset.h"

namespace supervins {

enum class BagCompression { kNone, kLz4, kBz2 };

struct FolderToBagOptions {
  BagTopics topics;  ///< the topics written (ground_truth: empty = /supervins/ground_truth)
  BagCompression compression = BagCompression::kNone;
  /// Off: EuRoC's topics only, as a real EuRoC bag has them (a run then takes the calibration
  /// from the config, and the ground truth from --gt).
  bool write_calibration = true;
  bool write_ground_truth = true;
  double progress_interval_s = 2.0;
};

struct BagToFolderOptions {
  /// The IMU sensor.yaml of a bag that carries none (the config's noise as densities).
  std::optional<ImuCalibration> imu_calibration;
  double progress_interval_s = 2.0;
};

struct ConversionSummary {
  std::size_t frames = 0;
  std::size_t images = 0;
  std::size_t images_skipped = 0;  ///< could not be decoded (logged)
  std::size_t imu_samples = 0;
  std::size_t ground_truth = 0;
  double seconds = 0.0;
  std::uintmax_t bytes = 0;  ///< of the file or folder written
};

/// Writes `bag_file` (atomically: a failure leaves nothing). Throws InputError.
ConversionSummary convertFolderToBag(const EurocDataset& folder, const std::filesystem::path& bag_file,
                                     const FolderToBagOptions& options = {});

/// Writes the folder `out_root` (holding mav0/; must not exist yet, written under a temporary
/// name and renamed at the end). The bag must carry its calibration or have been given one
/// (BagDataset::useCalibration, options.imu_calibration). Throws InputError.
ConversionSummary convertBagToFolder(const BagDataset& bag, const std::filesystem::path& out_root,
                                     const BagToFolderOptions& options = {});

}  // namespace supervins

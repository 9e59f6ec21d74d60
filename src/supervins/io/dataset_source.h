#pragma once
// A recorded sequence as the runs read it: camera frames and IMU samples in time order, the
// calibration, and ground truth when there is one. Implemented by the EuRoC/ASL folder
// (EurocDataset) and by a ROS 1 bag (BagDataset, src/supervins/bag/); the pipeline, the loop
// stage and the commands see only this.
//
// Everything except the images is held in memory once the source is open; images are decoded
// when a consumer asks for one, by frame and camera. An implementation must allow image reads
// from two threads at once (the front end's and the loop closure's).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/sensor_data.h"
#include "supervins/io/trajectory_io.h"

namespace supervins {

/// Why an image could not be used (DatasetSource::tryLoadFrameImage).
enum class ImageFault { kNone, kUndecodable, kNot8Bit, kWrongSize };
const char* toString(ImageFault fault);

struct LoadedImage {
  cv::Mat image;  ///< grey, 8-bit, the calibration's size; empty when `fault` is set
  ImageFault fault = ImageFault::kNone;
  std::string message;  ///< what is wrong with the image, for the log
};

class DatasetSource {
 public:
  DatasetSource() = default;
  DatasetSource(const DatasetSource&) = delete;
  DatasetSource& operator=(const DatasetSource&) = delete;
  virtual ~DatasetSource() = default;

  /// The folder (mav0/) or the file, for messages.
  virtual std::string name() const = 0;
  bool isStereo() const { return cam1().has_value(); }
  virtual const CameraCalibration& cam0() const = 0;
  virtual const std::optional<CameraCalibration>& cam1() const = 0;
  virtual const ImuCalibration& imuCalibration() const = 0;
  /// True when cam0()/cam1()/imuCalibration() are the dataset's own (EuRoC sensor.yaml, or the
  /// calibration a converted bag carries): a config may then leave them out. False when the
  /// caller supplied them (a plain bag has no calibration; the config must give it).
  virtual bool shipsCalibration() const = 0;

  /// Camera frames in time order. `left`/`right` name the images: the files of a folder, or
  /// `file.bag:topic@t` for a bag (read the images through tryLoadFrameImage, never as files).
  virtual const std::vector<CameraFrameRef>& frames() const = 0;
  virtual const std::vector<ImuSample>& imu() const = 0;
  /// Frames listed but without an image (skipped when the source was opened).
  virtual std::size_t missingImages() const = 0;
  /// Ground truth in the body (IMU) frame, when the dataset has it.
  virtual const std::optional<std::vector<GroundTruthState>>& groundTruth() const = 0;

  /// The image of camera `camera` (0 = left, 1 = right) of `frame`, grey 8-bit, checked against
  /// `calibration`'s resolution; a fault is returned, not thrown, so that a run can skip a bad
  /// frame as it skips a missing one.
  virtual LoadedImage tryLoadFrameImage(const CameraFrameRef& frame, int camera,
                                        const CameraCalibration& calibration) const = 0;
  /// The same, throwing InputError naming the image when it cannot be used.
  cv::Mat loadFrameImage(const CameraFrameRef& frame, int camera, const CameraCalibration& calibration) const;

  /// All IMU samples and frames merged in time order; at equal stamps IMU comes first, so that
  /// a consumer has the IMU up to a frame's time when the frame arrives.
  class Stream {
   public:
    explicit Stream(const DatasetSource& source) : source_(source) {}
    std::optional<SensorEvent> next();

   private:
    const DatasetSource& source_;
    std::size_t imu_index_ = 0;
    std::size_t frame_index_ = 0;
  };
  Stream stream() const { return Stream(*this); }
};

/// Decodes an encoded image (PNG, JPEG, ... as a file holds it or a CompressedImage carries it)
/// and checks it as tryLoadFrameImage does: 8-bit (colour is converted to grey), the
/// calibration's size. `size_source` names where the expected size came from, for the message.
LoadedImage checkGreyImage(cv::Mat image, const CameraCalibration& calibration, const char* size_source);

}  // namespace supervins

#include "supervins/io/dataset_source.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"

namespace supervins {

const char* toString(ImageFault fault) {
  switch (fault) {
    case ImageFault::kNone:
      return "ok";
    case ImageFault::kUndecodable:
      return "undecodable";
    case ImageFault::kNot8Bit:
      return "not_8bit";
    case ImageFault::kWrongSize:
      return "wrong_size";
  }
  return "unknown";
}

LoadedImage checkGreyImage(cv::Mat image, const CameraCalibration& calibration, const char* size_source) {
  LoadedImage out;
  if (image.empty()) {
    out.fault = ImageFault::kUndecodable;
    out.message = "cannot decode image";
    return out;
  }
  if (image.depth() != CV_8U) {
    out.fault = ImageFault::kNot8Bit;
    out.message = "expected an 8-bit image";
    return out;
  }
  if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2GRAY);
  if (image.cols != calibration.width || image.rows != calibration.height) {
    out.fault = ImageFault::kWrongSize;
    out.message = fmt::format("image is {}x{}, but {} gives resolution {}x{}", image.cols, image.rows, size_source,
                              calibration.width, calibration.height);
    return out;
  }
  out.image = std::move(image);
  return out;
}

cv::Mat DatasetSource::loadFrameImage(const CameraFrameRef& frame, int camera,
                                      const CameraCalibration& calibration) const {
  LoadedImage loaded = tryLoadFrameImage(frame, camera, calibration);
  if (loaded.fault != ImageFault::kNone) {
    const std::string image_name = camera == 0 || !frame.right ? frame.left.string() : frame.right->string();
    throw InputError(image_name, 0, loaded.message);
  }
  return std::move(loaded.image);
}

std::optional<SensorEvent> DatasetSource::Stream::next() {
  const auto& imu = source_.imu();
  const auto& frames = source_.frames();
  const bool have_imu = imu_index_ < imu.size();
  const bool have_frame = frame_index_ < frames.size();
  if (!have_imu && !have_frame) return std::nullopt;
  if (have_imu && (!have_frame || imu[imu_index_].t <= frames[frame_index_].t)) return imu[imu_index_++];
  return frames[frame_index_++];
}

}  // namespace supervins

#include "supervins/bag/ros_messages.h"

#include <cstring>
#include <stdexcept>

#include <fmt/format.h>
#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgproc.hpp>

namespace supervins::bag_detail {

namespace {

namespace enc = sensor_msgs::image_encodings;

struct EncodingLayout {
  int type;        ///< OpenCV type of the pixels as stored
  int conversion;  ///< cv::cvtColor code to grey, or -1 when already grey
};

bool layoutOf(const std::string& encoding, EncodingLayout& layout) {
  if (encoding == enc::MONO8 || encoding == enc::TYPE_8UC1)
    layout = {CV_8UC1, -1};
  else if (encoding == enc::BGR8)
    layout = {CV_8UC3, cv::COLOR_BGR2GRAY};
  else if (encoding == enc::RGB8)
    layout = {CV_8UC3, cv::COLOR_RGB2GRAY};
  else if (encoding == enc::BGRA8)
    layout = {CV_8UC4, cv::COLOR_BGRA2GRAY};
  else if (encoding == enc::RGBA8)
    layout = {CV_8UC4, cv::COLOR_RGBA2GRAY};
  // OpenCV names a Bayer pattern by its second row: ROS' RGGB is OpenCV's BG.
  else if (encoding == enc::BAYER_RGGB8)
    layout = {CV_8UC1, cv::COLOR_BayerBG2GRAY};
  else if (encoding == enc::BAYER_BGGR8)
    layout = {CV_8UC1, cv::COLOR_BayerRG2GRAY};
  else if (encoding == enc::BAYER_GBRG8)
    layout = {CV_8UC1, cv::COLOR_BayerGR2GRAY};
  else if (encoding == enc::BAYER_GRBG8)
    layout = {CV_8UC1, cv::COLOR_BayerGB2GRAY};
  else
    return false;
  return true;
}

}  // namespace

ros::Time toRosTime(TimestampNs t) {
  if (t < 0) throw std::invalid_argument(fmt::format("time stamp {} ns is negative; ROS time cannot hold it", t));
  ros::Time time;
  time.fromNSec(static_cast<std::uint64_t>(t));
  return time;
}

TimestampNs fromRosTime(const ros::Time& t) {
  return static_cast<TimestampNs>(t.toNSec());
}

bool isSupportedEncoding(const std::string& encoding) {
  EncodingLayout layout{};
  return layoutOf(encoding, layout);
}

cv::Mat greyImage(const sensor_msgs::Image& message) {
  EncodingLayout layout{};
  if (!layoutOf(message.encoding, layout))
    throw std::invalid_argument(fmt::format("encoding '{}' is not supported", message.encoding));
  const int rows = static_cast<int>(message.height);
  const int cols = static_cast<int>(message.width);
  const std::size_t row_bytes = static_cast<std::size_t>(cols) * CV_ELEM_SIZE(layout.type);
  if (rows <= 0 || cols <= 0 || message.step < row_bytes ||
      message.data.size() < static_cast<std::size_t>(message.step) * static_cast<std::size_t>(rows))
    throw std::invalid_argument(fmt::format("{}x{} {} image with step {} holds {} bytes of data", cols, rows,
                                            message.encoding, message.step, message.data.size()));
  // The message owns the pixels; a view of them is converted (or copied) into an owned Mat.
  const cv::Mat view(rows, cols, layout.type, const_cast<std::uint8_t*>(message.data.data()), message.step);
  cv::Mat grey;
  if (layout.conversion < 0) {
    grey = view.clone();
  } else {
    cv::cvtColor(view, grey, layout.conversion);
  }
  return grey;
}

sensor_msgs::Image monoImageMessage(const cv::Mat& grey, TimestampNs t, const std::string& frame_id) {
  if (grey.type() != CV_8UC1) throw std::invalid_argument("monoImageMessage: expected an 8-bit grey image");
  sensor_msgs::Image message;
  message.header.stamp = toRosTime(t);
  message.header.frame_id = frame_id;
  message.height = static_cast<std::uint32_t>(grey.rows);
  message.width = static_cast<std::uint32_t>(grey.cols);
  message.encoding = enc::MONO8;
  message.is_bigendian = 0;
  message.step = static_cast<std::uint32_t>(grey.cols);
  message.data.resize(static_cast<std::size_t>(grey.rows) * static_cast<std::size_t>(grey.cols));
  for (int r = 0; r < grey.rows; ++r)
    std::memcpy(message.data.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(grey.cols), grey.ptr(r),
                static_cast<std::size_t>(grey.cols));
  return message;
}

}  // namespace supervins::bag_detail

#pragma once
// The ROS 1 side of the bag module (internal: only this module's .cpp files include it, since
// ROS 1's message headers need C++17). Conversions between ROS messages and the project's
// values, and light message types that read only the start of an image message, so that a bag
// can be indexed without copying every image.

#include <cstdint>
#include <string>

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <ros/time.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <opencv2/core.hpp>

#include "supervins/common/time.h"

namespace supervins::bag_detail {

/// ROS time from exact nanoseconds (negative times do not exist in ROS).
ros::Time toRosTime(TimestampNs t);
TimestampNs fromRosTime(const ros::Time& t);

/// The header, size and encoding of a sensor_msgs/Image, without its pixels.
struct RawImageInfo {
  ros::Time stamp;
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::string encoding;
};

/// The header and format of a sensor_msgs/CompressedImage, without its data.
struct CompressedImageInfo {
  ros::Time stamp;
  std::string format;
};

/// Whether `encoding` is one this reader turns into grey 8-bit (mono8, 8UC1, bgr8, rgb8,
/// bgra8, rgba8, the 8-bit Bayer patterns).
bool isSupportedEncoding(const std::string& encoding);

/// The grey 8-bit image a sensor_msgs/Image holds. Throws std::invalid_argument for an
/// unsupported encoding or a data size that does not match width x height x channels.
cv::Mat greyImage(const sensor_msgs::Image& message);

/// The image as a mono8 sensor_msgs/Image (the EuRoC bags' encoding), stamped `t`.
sensor_msgs::Image monoImageMessage(const cv::Mat& grey, TimestampNs t, const std::string& frame_id);

}  // namespace supervins::bag_detail

namespace ros {
namespace message_traits {

// The info types stand for the real messages (same MD5 and type name), so that
// rosbag::MessageInstance::instantiate accepts them for those connections only.
template <>
struct MD5Sum<supervins::bag_detail::RawImageInfo> {
  static const char* value() { return MD5Sum<sensor_msgs::Image>::value(); }
  static const char* value(const supervins::bag_detail::RawImageInfo&) { return value(); }
};
template <>
struct DataType<supervins::bag_detail::RawImageInfo> {
  static const char* value() { return DataType<sensor_msgs::Image>::value(); }
  static const char* value(const supervins::bag_detail::RawImageInfo&) { return value(); }
};
template <>
struct MD5Sum<supervins::bag_detail::CompressedImageInfo> {
  static const char* value() { return MD5Sum<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const supervins::bag_detail::CompressedImageInfo&) { return value(); }
};
template <>
struct DataType<supervins::bag_detail::CompressedImageInfo> {
  static const char* value() { return DataType<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const supervins::bag_detail::CompressedImageInfo&) { return value(); }
};

}  // namespace message_traits

namespace serialization {

// Reads the leading fields and stops: the rest of the record (the pixels) is never copied.
template <>
struct Serializer<supervins::bag_detail::RawImageInfo> {
  template <typename Stream>
  static void read(Stream& stream, supervins::bag_detail::RawImageInfo& m) {
    std::uint32_t seq = 0;
    std::string frame_id;
    stream.next(seq);
    stream.next(m.stamp);
    stream.next(frame_id);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.encoding);
  }
};
template <>
struct Serializer<supervins::bag_detail::CompressedImageInfo> {
  template <typename Stream>
  static void read(Stream& stream, supervins::bag_detail::CompressedImageInfo& m) {
    std::uint32_t seq = 0;
    std::string frame_id;
    stream.next(seq);
    stream.next(m.stamp);
    stream.next(frame_id);
    stream.next(m.format);
  }
};

}  // namespace serialization
}  // namespace ros

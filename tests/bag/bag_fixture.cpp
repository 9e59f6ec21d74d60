#include "bag_fixture.h"

#include <cstring>

#include <opencv2/imgproc.hpp>

namespace supervins::test {

cv::Mat testImage(int width, int height, int seed) {
  cv::Mat image(height, width, CV_8UC1);
  cv::RNG rng(static_cast<std::uint64_t>(seed) + 1);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);
  return image;
}

ros::Time rosTime(std::int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(t_ns));
  return t;
}

sensor_msgs::Imu imuMessage(std::int64_t t_ns, double gyro_x, double accel_z) {
  sensor_msgs::Imu m;
  m.header.stamp = rosTime(t_ns);
  m.header.frame_id = "imu0";
  m.angular_velocity.x = gyro_x;
  m.angular_velocity.y = 0.25;
  m.linear_acceleration.z = accel_z;
  return m;
}

sensor_msgs::Image imageMessage(std::int64_t t_ns, const cv::Mat& image, const std::string& encoding) {
  sensor_msgs::Image m;
  m.header.stamp = rosTime(t_ns);
  m.header.frame_id = "cam0";
  m.height = static_cast<std::uint32_t>(image.rows);
  m.width = static_cast<std::uint32_t>(image.cols);
  m.encoding = encoding;
  cv::Mat stored = image;
  if (encoding == "rgb8") cv::cvtColor(image, stored, cv::COLOR_BGR2RGB);
  m.step = static_cast<std::uint32_t>(stored.cols * stored.elemSize());
  m.data.resize(static_cast<std::size_t>(m.step) * static_cast<std::size_t>(stored.rows));
  for (int r = 0; r < stored.rows; ++r)
    std::memcpy(m.data.data() + static_cast<std::size_t>(r) * m.step, stored.ptr(r), m.step);
  return m;
}

void writeSimpleBag(const std::filesystem::path& file, int frames, bool stereo, std::int64_t t0_ns) {
  rosbag::Bag bag(file.string(), rosbag::bagmode::Write);
  constexpr std::int64_t kImuPeriod = 5'000'000;
  constexpr std::int64_t kFramePeriod = 50'000'000;
  for (std::int64_t t = t0_ns; t <= t0_ns + frames * kFramePeriod; t += kImuPeriod) {
    bag.write("/imu0", rosTime(t), imuMessage(t, 1e-3 * static_cast<double>((t - t0_ns) / kImuPeriod), 9.81));
    if ((t - t0_ns) % kFramePeriod == 0 && (t - t0_ns) / kFramePeriod < frames) {
      const int k = static_cast<int>((t - t0_ns) / kFramePeriod);
      bag.write("/cam0/image_raw", rosTime(t), imageMessage(t, testImage(64, 48, 2 * k), "mono8"));
      if (stereo) bag.write("/cam1/image_raw", rosTime(t), imageMessage(t, testImage(64, 48, 2 * k + 1), "mono8"));
    }
  }
}

}  // namespace supervins::test

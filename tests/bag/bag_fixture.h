#pragma once
// Small bags written with the rosbag C++ API, message by message, for the bag source's tests:
// what a camera driver, a VINS-Fusion user or a broken recording leaves on disk.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <opencv2/core.hpp>

namespace supervins::test {

/// A textured 8-bit grey image, different for every `seed` (so that frames can be told apart).
cv::Mat testImage(int width, int height, int seed);

sensor_msgs::Imu imuMessage(std::int64_t t_ns, double gyro_x, double accel_z);
/// `image` is grey (mono8, 8UC1), BGR (bgr8) or 16-bit (mono16); rgb8 swaps the channels.
sensor_msgs::Image imageMessage(std::int64_t t_ns, const cv::Mat& image, const std::string& encoding);

ros::Time rosTime(std::int64_t t_ns);

/// A bag with `frames` mono8 images on /cam0/image_raw (and /cam1/image_raw when `stereo`) at
/// 20 Hz and IMU on /imu0 at 200 Hz from t0, all stamped with the header time.
void writeSimpleBag(const std::filesystem::path& file, int frames, bool stereo, std::int64_t t0_ns = 1'000'000'000);

}  // namespace supervins::test

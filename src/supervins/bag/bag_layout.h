#pragma once
// What `supervins convert` writes into a bag besides EuRoC's own topics, and what the bag
// source looks for: the folder's calibration (each sensor.yaml, verbatim, as one std_msgs/String)
// and its ground truth (the body = IMU pose, geometry_msgs/TransformStamped). Other ROS tools
// ignore these topics; `rosbag play` into VINS-Fusion is unaffected.

namespace supervins::bag_layout {

inline constexpr const char* kCalibrationCam0 = "/supervins/calibration/cam0";
inline constexpr const char* kCalibrationCam1 = "/supervins/calibration/cam1";
inline constexpr const char* kCalibrationImu0 = "/supervins/calibration/imu0";
inline constexpr const char* kGroundTruth = "/supervins/ground_truth";

/// header.frame_id / child_frame_id of what convert writes (EuRoC's sensor names).
inline constexpr const char* kWorldFrame = "world";
inline constexpr const char* kBodyFrame = "imu0";
inline constexpr const char* kCam0Frame = "cam0";
inline constexpr const char* kCam1Frame = "cam1";

}  // namespace supervins::bag_layout

#pragma once
// Trajectory files: TUM text (`t tx ty tz qx qy qz qw`, seconds), EuRoC ground-truth CSV
// (`t[ns], p, q_wxyz, v, b_g, b_a`, or just p and q) and KITTI 3x4 pose rows (no time stamps).
// The readers refuse, naming file:line, what cannot be a pose: non-finite numbers, quaternions
// far from unit length, and positions beyond 1e8 m from the origin (not metres, or garbage).

#include <filesystem>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "supervins/common/pose.h"
#include "supervins/io/sensor_data.h"

namespace supervins {

/// A full EuRoC ground-truth state (state_groundtruth_estimate0/data.csv).
struct GroundTruthState {
  StampedPose pose;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  bool has_velocity_and_biases = false;
};

/// TUM text. Time stamps must increase. A repeated time stamp keeps the last line (what the
/// TUM benchmark tools do) and logs one warning with the count.
Trajectory readTum(const std::filesystem::path& path);
/// Full precision: exact nanosecond time stamps and shortest round-trip doubles.
void writeTum(const std::filesystem::path& path, const Trajectory& trajectory);

/// EuRoC CSV with 8 (t, p, q_wxyz) or 17 (… v, b_g, b_a) columns; time in ns.
std::vector<GroundTruthState> readEurocStates(const std::filesystem::path& path);
Trajectory readEurocTrajectory(const std::filesystem::path& path);
void writeEurocStates(const std::filesystem::path& path, const std::vector<GroundTruthState>& states);
/// EuRoC imu0/data.csv (`t[ns], w_xyz [rad/s], a_xyz [m/s^2]`), what EurocDataset reads back.
void writeEurocImu(const std::filesystem::path& path, const std::vector<ImuSample>& samples);

/// KITTI: 12 numbers per line (row-major 3x4 [R|t]). Without a times file the poses get
/// time stamps 0, 1, 2 ... seconds, so that index pairing and time pairing agree.
Trajectory readKitti(const std::filesystem::path& path, const std::optional<std::filesystem::path>& times = {});

enum class TrajectoryFormat { kTum, kEurocCsv, kKitti };

/// Tells the format from the first data row: 12 fields = KITTI, 17 fields or a ".csv" file
/// with 8 = EuRoC, 8 fields otherwise = TUM. Throws InputError for anything else.
TrajectoryFormat detectTrajectoryFormat(const std::filesystem::path& path);

/// Picks the reader from the content: 12 fields = KITTI, 8 fields with a first column in
/// seconds = TUM, a ".csv" file with integer ns time stamps = EuRoC.
Trajectory readTrajectory(const std::filesystem::path& path);

}  // namespace supervins

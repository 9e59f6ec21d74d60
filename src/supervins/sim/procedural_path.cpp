#include "supervins/sim/procedural_path.h"

#include <cmath>
#include <numbers>

namespace supervins::sim {

Trajectory proceduralTrajectory(double duration_s, TimestampNs t0, const ProceduralPathOptions& options) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  // Incommensurate periods, so the figure does not close on itself within a minute.
  constexpr double kPeriodX = 23.0, kPeriodY = 17.0, kPeriodZ = 11.0;
  // Body axes in the world at zero yaw/pitch/roll: body z (the optical axis) forward along x,
  // body x up, body y = z cross x.
  Eigen::Matrix3d R_level;
  R_level.col(0) = Eigen::Vector3d::UnitZ();
  R_level.col(2) = Eigen::Vector3d::UnitX();
  R_level.col(1) = R_level.col(2).cross(R_level.col(0));

  Trajectory out;
  const auto count = static_cast<std::size_t>(std::ceil(duration_s * options.rate_hz)) + 1;
  out.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / options.rate_hz;
    StampedPose pose;
    pose.t = t0 + static_cast<TimestampNs>(std::llround(t * 1e9));
    pose.p = {options.amplitude_x_m * std::sin(kTwoPi * t / kPeriodX),
              options.amplitude_y_m * std::sin(kTwoPi * t / kPeriodY + 0.7),
              options.height_m + options.amplitude_z_m * std::sin(kTwoPi * t / kPeriodZ)};
    const double yaw = kTwoPi * t / 40.0 + 0.9 * std::sin(kTwoPi * t / 13.0);
    const double pitch = 0.15 * std::sin(kTwoPi * t / 7.0);
    const double roll = 0.10 * std::sin(kTwoPi * t / 5.0 + 1.0);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                              Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                              Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix() * R_level;
    pose.q = Eigen::Quaterniond(R).normalized();
    out.push_back(pose);
  }
  return out;
}

}  // namespace supervins::sim

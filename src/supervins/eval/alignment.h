#pragma once
// Aligning an estimated trajectory to ground truth before the absolute error is measured.
// SE(3) and Sim(3) are Umeyama's closed form (Eigen::umeyama); position+yaw (4-DoF) is the right
// choice for visual-inertial odometry, whose roll, pitch and scale are observable and whose yaw
// and position are not (Zhang & Scaramuzza, IROS 2018).

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins::eval {

enum class AlignmentKind { kNone, kSe3, kSim3, kPositionYaw };

/// "none", "se3", "sim3", "posyaw"; throws std::invalid_argument otherwise.
AlignmentKind parseAlignmentKind(const std::string& name);
std::string toString(AlignmentKind kind);

/// p_gt ~= scale * R * p_est + t
struct Alignment {
  AlignmentKind kind = AlignmentKind::kNone;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& p_est) const { return scale * rotation * p_est + translation; }
  Eigen::Quaterniond apply(const Eigen::Quaterniond& q_est) const { return Eigen::Quaterniond(rotation) * q_est; }
};

/// Least-squares alignment of corresponding positions (same length, >= 3 for SE(3)/Sim(3),
/// >= 2 for position+yaw). Throws std::invalid_argument when there are too few points or
/// the Sim(3) scale is degenerate (all estimate points coincide).
Alignment alignPositions(const std::vector<Eigen::Vector3d>& estimate, const std::vector<Eigen::Vector3d>& ground_truth,
                         AlignmentKind kind);

}  // namespace supervins::eval

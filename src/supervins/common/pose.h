#pragma once
// A pose with its time stamp: the unit in which trajectories are read, written and evaluated.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/common/time.h"

namespace supervins {

/// T_world_body at time t: p_world = q * p_body + p.
struct StampedPose {
  TimestampNs t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();

  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.toRotationMatrix();
    T.translation() = p;
    return T;
  }
};

using Trajectory = std::vector<StampedPose>;

}  // namespace supervins

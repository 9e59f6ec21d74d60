#pragma once
// The status file written next to a run's trajectory (`<out>.status.csv`): every output pose
// with whether the estimator was tracking or lost (dead reckoning while re-initialising), so
// that eval and reports can tell them apart. The TUM trajectory holds the tracked poses only.
//
//   # t_ns,status,x,y,z,qx,qy,qz,qw
//   1403715273262142976,tracking,0.1,0.2,0.3,0,0,0,1

#include <filesystem>
#include <string>
#include <vector>

#include "supervins/common/pose.h"

namespace supervins {

struct PoseWithStatus {
  StampedPose pose;
  bool tracking = true;  ///< false: lost (dead-reckoned)
};

/// The status file's path for a trajectory written to `trajectory`.
std::filesystem::path poseStatusPath(const std::filesystem::path& trajectory);

/// Written atomically.
void writePoseStatus(const std::filesystem::path& path, const std::vector<PoseWithStatus>& poses);

/// Throws InputError naming the file and line for a malformed row or an unknown status.
std::vector<PoseWithStatus> readPoseStatus(const std::filesystem::path& path);

}  // namespace supervins

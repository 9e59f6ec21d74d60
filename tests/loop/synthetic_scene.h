#pragma once
// A synthetic world for loop-closure tests: landmarks with descriptors on the inside wall of a
// cylinder, a body circling inside it and looking outwards, and a VIO that drifts in yaw and
// position at constant rates. Keyframes carry what the estimator would hand to loop closure:
// noisy pixels, noisy descriptors, and 3D points in the *drifted* world (the estimator's local
// map is consistent with its own drifted pose).

#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "supervins/common/pose.h"
#include "supervins/loop/four_dof.h"
#include "supervins/loop/loop_keyframe.h"

namespace supervins::loop::synthetic {

struct Scene {
  std::vector<Eigen::Vector3d> landmarks;
  DescriptorMatrix descriptors;
};

/// `count` landmarks uniformly on a cylinder (axis z) of `radius`, z in [0, 4] m.
Scene cylinderScene(int count, double radius, int dimension, std::mt19937_64& rng);

struct CameraModel {
  double focal_px = 320.0;
  int width = 640;
  int height = 480;
};

/// Camera looking along the body x axis (camera z = body x, camera x = -body y, y = -body z).
Eigen::Isometry3d forwardCamera();

/// Body on a circle of `radius` at height 2 m, facing outwards, at angle `angle` (rad).
Eigen::Isometry3d circlePose(double radius, double angle);

/// Drift at time t: yaw_rate * t about z and velocity * t.
FourDofTransform driftAt(double t_s, double yaw_rate, const Eigen::Vector3d& velocity);

struct ObservationNoise {
  double pixel_sigma = 0.5;
  float descriptor_sigma = 0.05f;
  double point_sigma_m = 0.02;
};

/// What the estimator would hand over for a keyframe at T_true, with the VIO at T_vio.
/// `landmarks`, when given, receives the landmark of every feature.
LoopKeyframeInput observe(const Scene& scene, TimestampNs t, const Eigen::Isometry3d& T_world_body_true,
                          const Eigen::Isometry3d& T_world_body_vio, const CameraModel& camera,
                          const ObservationNoise& noise, std::mt19937_64& rng, std::vector<int>* landmarks = nullptr);

/// Root-mean-square position error of `estimate` against `truth` (same length, same order).
double positionRmse(const Trajectory& estimate, const Trajectory& truth);

}  // namespace supervins::loop::synthetic

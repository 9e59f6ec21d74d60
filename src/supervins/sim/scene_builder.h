#pragma once
// Builds an indoor scene of the EuRoC kind around a flight path: a Vicon-room-sized room
// (about 8 x 8 x 4 m) with furniture-sized blocks and posters, or a machine-hall-sized space
// (about 20 x 20 x 10 m) with machines, pillars, shelves and beams. The room is grown to hold
// the path with a margin, and no object comes closer to the path than the clearance, so the
// trajectory always stays in free space; objects fill the rest, which puts most surfaces 1-6 m
// from the camera, as in EuRoC.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "supervins/sim/scene.h"
#include "supervins/sim/texture_library.h"

namespace supervins::sim {

enum class SceneKind {
  kAuto,  ///< machine hall when the path spans more than 9 m horizontally, else Vicon room
  kViconRoom,
  kMachineHall,
};

struct SceneConfig {
  SceneKind kind = SceneKind::kAuto;
  /// No surface comes closer than this to any path point [m]. EuRoC's MAV flies about this
  /// close to obstacles; the camera centres are < 0.1 m from the body origin.
  double clearance_m = 0.5;
  /// Walls stand at least this far beyond the path's horizontal extent [m].
  double wall_margin_m = 1.2;
  /// The floor lies this far below the path's lowest point [m] (EuRoC's flights start close
  /// to the ground).
  double floor_margin_m = 0.5;
  /// Objects placed (tries stop after 60 attempts per object); 0 means the kind's default
  /// (Vicon room 30, machine hall 90).
  int object_count = 0;
  /// Posters on the walls; -1 means the kind's default (Vicon room 16, machine hall 24).
  int poster_count = -1;
  /// Direction towards the light (world frame) and the ambient share of the shading.
  Eigen::Vector3d light_direction = Eigen::Vector3d(0.35, 0.2, 1.0);
  double ambient = 0.6;
  TextureConfig textures;
};

/// The kind that kAuto picks for a path.
SceneKind resolveSceneKind(SceneKind kind, const std::vector<Eigen::Vector3d>& path);

/// Builds the scene. `path` holds body positions along the whole flight (any sampling dense
/// enough that consecutive points are < clearance/2 apart). Deterministic for a given seed.
Scene buildScene(const SceneConfig& config, const std::vector<Eigen::Vector3d>& path, const TextureLibrary& textures,
                 std::uint64_t seed);

}  // namespace supervins::sim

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

#include "supervins/sim/lighting.h"
#include "supervins/sim/scene.h"
#include "supervins/sim/texture_library.h"

namespace supervins::sim {

enum class SceneKind {
  kAuto,  ///< machine hall when the path spans more than 9 m horizontally, else Vicon room
  kViconRoom,
  kMachineHall,
};

/// What the surfaces are made of beyond their textures. Defaults: every surface textured and
/// matte, as before.
struct MaterialConfig {
  /// Share of the surfaces painted plain (near-uniform reflectance: painted walls, floors,
  /// machine casings): each room face and each object independently; posters never.
  double plain_share = 0.0;
  double plain_noise = 0.015;  ///< relative std of a plain surface's reflectance
  /// Share of the objects (and room faces) with a specular coat (Blinn-Phong).
  double specular_share = 0.0;
  /// Peak of the highlight relative to a white matte surface facing the same light.
  double specular_strength = 0.8;
  double shininess = 40.0;  ///< Blinn-Phong exponent: larger is a smaller, sharper highlight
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
  MaterialConfig materials;
};

/// The kind that kAuto picks for a path.
SceneKind resolveSceneKind(SceneKind kind, const std::vector<Eigen::Vector3d>& path);

/// Builds the scene. `path` holds body positions along the whole flight (any sampling dense
/// enough that consecutive points are < clearance/2 apart). Deterministic for a given seed.
/// With `lighting.lamps` > 0, lamps are placed under the ceiling (clear of the path and of
/// the objects) with a small emitting housing each; plain materials need paint textures in
/// `textures` (addPaintTextures).
Scene buildScene(const SceneConfig& config, const std::vector<Eigen::Vector3d>& path, const TextureLibrary& textures,
                 std::uint64_t seed, const LightingConfig& lighting = {});

/// Adds the paint textures that plain materials use (none when plain_share is 0).
void addPaintTextures(const MaterialConfig& config, std::uint64_t seed, TextureLibrary& textures);

}  // namespace supervins::sim

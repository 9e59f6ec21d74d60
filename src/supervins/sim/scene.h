#pragma once
// The simulated world: oriented boxes with a textured material on each face. The room is a box
// seen from inside; furniture, machines, pillars and posters are solid boxes. Boxes are what
// indoor scenes of the EuRoC kind are made of, and a ray meets one in a few slab tests, which
// is what makes rendering 752x480 stereo at many sub-frames per image affordable on two cores.

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/sim/lighting.h"

namespace supervins::sim {

struct SurfaceMaterial {
  std::uint32_t texture = 0;       ///< index into the TextureLibrary
  float metres_per_repeat = 1.0f;  ///< the texture's width on the surface [m]
  float u_offset = 0.0f;           ///< in texture widths
  float v_offset = 0.0f;
  bool swap_uv = false;  ///< rotates the texture by 90 degrees
  /// Reflectance scale times the fixed light's Lambertian shading of this face.
  float brightness = 1.0f;
  /// Reflectance scale alone (what lamp light is multiplied by).
  float reflectance = 1.0f;
  /// Blinn-Phong specular coefficient (0: matte) and exponent: a highlight of the lamps and of
  /// the directional light that moves with the viewpoint (painted metal, plastic, varnish).
  float specular = 0.0f;
  float shininess = 32.0f;
  /// Radiance the face emits at its lamp's full level (a lamp's own face); `lamp` indexes
  /// Scene::lamps, -1 for none.
  float emission = 0.0f;
  std::int32_t lamp = -1;
};

struct SceneBox {
  Eigen::Matrix3d R_world_box = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< in the world
  Eigen::Vector3d half_extent = Eigen::Vector3d::Ones();
  bool interior = false;  ///< seen from inside: the room
  /// Face 2k is the -k side of box axis k, face 2k+1 the +k side.
  std::array<SurfaceMaterial, 6> faces;
  std::string label;

  /// Outward normal of a face in the world (for the interior box: the normal into the room).
  Eigen::Vector3d faceNormal(int face) const {
    const double sign = (face % 2 == 1 ? 1.0 : -1.0) * (interior ? -1.0 : 1.0);
    return sign * R_world_box.col(face / 2);
  }
};

struct RayHit {
  double distance = 0.0;  ///< along the (unit) direction [m]
  std::size_t box = 0;
  int face = 0;
  Eigen::Vector2d surface_uv = Eigen::Vector2d::Zero();  ///< metres on the face, from its corner
};

class Scene {
 public:
  std::vector<SceneBox> boxes;
  /// Light sources (lighting.h); their light on the boxes is baked by SceneLightmaps.
  std::vector<Lamp> lamps;
  /// Towards the fixed directional light (world, unit) and its share of the ambient shading
  /// that SurfaceMaterial::brightness holds: what specular highlights of that light need.
  Eigen::Vector3d light_direction = Eigen::Vector3d::UnitZ();
  float directional_share = 0.0f;

  /// Distance from a point to the nearest surface; negative inside a solid box or outside the
  /// room. Used to keep the trajectory in free space.
  double clearance(const Eigen::Vector3d& p_world) const;
  /// Nearest surface along a ray (any direction length). Scalar reference for tests.
  std::optional<RayHit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;
};

/// The ray o + t d (box frame) against the box [-h, h]: the parameters where it enters and
/// leaves the slabs of all three axes (t_near > t_far: it misses).
inline std::pair<double, double> slabInterval(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                              const Eigen::Vector3d& h) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double inv = 1.0 / d[k];
    const double t0 = (-h[k] - o[k]) * inv;
    const double t1 = (h[k] - o[k]) * inv;
    t_near = std::max(t_near, std::min(t0, t1));
    t_far = std::min(t_far, std::max(t0, t1));
  }
  return {t_near, t_far};
}

/// In-face coordinates of a point on face `face` of a box with half extents `h`, in the box
/// frame: metres from the face's lower corner along the two other axes (k+1, k+2 mod 3).
inline Eigen::Vector2d faceCoordinates(const Eigen::Vector3d& p_box, const Eigen::Vector3d& h, int face) {
  const int k = face / 2;
  const int a = (k + 1) % 3;
  const int b = (k + 2) % 3;
  return {p_box[a] + h[a], p_box[b] + h[b]};
}

}  // namespace supervins::sim

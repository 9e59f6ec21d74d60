#include "supervins/sim/scene_builder.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "supervins/sim/counter_rng.h"

namespace supervins::sim {

namespace {

struct Bounds {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
};

Bounds boundsOf(const std::vector<Eigen::Vector3d>& points) {
  Bounds b;
  for (const auto& p : points) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

/// Distance from a point to a solid box (0 inside).
double distanceToSolid(const SceneBox& box, const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d p = box.R_world_box.transpose() * (p_world - box.center);
  return (p.cwiseAbs() - box.half_extent).cwiseMax(0.0).norm();
}

/// Everything that varies between the two kinds of scene.
struct Layout {
  Eigen::Vector3d min_room = Eigen::Vector3d(8.0, 8.0, 4.0);
  double wall_repeat_m = 2.5, floor_repeat_m = 2.0, ceiling_repeat_m = 3.0;
  int objects = 30;
  int posters = 16;
  bool machine_hall = false;
};

class Builder {
 public:
  Builder(const SceneConfig& config, const std::vector<Eigen::Vector3d>& path, const TextureLibrary& textures,
          std::uint64_t seed, const Layout& layout, const LightingConfig& lighting)
      : config_(config),
        lighting_(lighting),
        path_(path),
        textures_(textures),
        seed_(seed),
        rng_(seed, RandomStream::kScene, 0),
        layout_(layout) {
    large_ = textures.largeTextures();
    small_ = textures.smallTextures();
    if (large_.empty()) throw std::invalid_argument("buildScene: the texture library is empty");
    light_ = config.light_direction.normalized();
  }

  Scene build() {
    addRoom();
    if (layout_.machine_hall) {
      addPillars();
      addBeams();
    }
    for (int i = 0; i < layout_.objects; ++i) addObject();
    for (int i = 0; i < layout_.posters; ++i) addPoster();
    // Materials and lamps draw from streams of their own: with their defaults the scene is
    // exactly what it was before they existed.
    applyMaterials();
    addLamps();
    scene_.light_direction = light_;
    scene_.directional_share = static_cast<float>(1.0 - config_.ambient);
    return std::move(scene_);
  }

 private:
  double uniform(double lo, double hi) { return rng_.uniform(lo, hi); }
  std::size_t pick(const std::vector<std::size_t>& list) { return list[rng_.below(list.size())]; }

  bool isClear(const SceneBox& box) const {
    const double radius = box.half_extent.norm();
    for (const auto& p : path_) {
      if ((p - box.center).norm() - radius >= config_.clearance_m) continue;
      if (distanceToSolid(box, p) < config_.clearance_m) return false;
    }
    return true;
  }

  /// Paints every face of `box` with one texture (as a real object is one material), each face
  /// with its own offset and orientation, and shades it by the fixed light.
  void paint(SceneBox& box, std::uint32_t texture, double metres_per_repeat, double reflectance) {
    for (int f = 0; f < 6; ++f) {
      SurfaceMaterial& m = box.faces[static_cast<std::size_t>(f)];
      m.texture = texture;
      m.metres_per_repeat = static_cast<float>(metres_per_repeat * uniform(0.85, 1.15));
      m.u_offset = static_cast<float>(uniform(0.0, 2.0));
      m.v_offset = static_cast<float>(uniform(0.0, 2.0));
      m.swap_uv = rng_.below(2) == 1;
      const double lambert = std::max(0.0, box.faceNormal(f).dot(light_));
      m.brightness = static_cast<float>(reflectance * (config_.ambient + (1.0 - config_.ambient) * lambert));
      m.reflectance = static_cast<float>(reflectance);
    }
  }

  /// Plain (painted) and specular surfaces: each room face and each object on its own draw.
  void applyMaterials() {
    const MaterialConfig& mc = config_.materials;
    if (mc.plain_share <= 0.0 && mc.specular_share <= 0.0) return;
    const std::vector<std::size_t> paints = textures_.paintTextures();
    if (mc.plain_share > 0.0 && paints.empty())
      throw std::invalid_argument("buildScene: plain materials need paint textures (addPaintTextures)");
    CounterRng rng(seed_, RandomStream::kMaterials, 0);
    auto make_plain = [&](SurfaceMaterial& m, double repeat_m) {
      m.texture = static_cast<std::uint32_t>(paints[rng.below(paints.size())]);
      m.metres_per_repeat = static_cast<float>(repeat_m);
    };
    auto make_specular = [&](SurfaceMaterial& m) {
      m.specular = static_cast<float>(mc.specular_strength);
      m.shininess = static_cast<float>(mc.shininess);
    };
    for (SceneBox& box : scene_.boxes) {
      if (box.label == "poster") continue;
      if (box.interior) {
        for (SurfaceMaterial& m : box.faces) {
          if (rng.uniform() < mc.plain_share) make_plain(m, 4.0);
          if (rng.uniform() < mc.specular_share) make_specular(m);
        }
        continue;
      }
      const bool plain = rng.uniform() < mc.plain_share;
      const bool specular = rng.uniform() < mc.specular_share;
      const double repeat = std::max(1.0, 2.0 * box.half_extent.maxCoeff());
      // One material per object: the same paint on every face.
      const auto paint = plain ? paints[rng.below(paints.size())] : 0;
      for (SurfaceMaterial& m : box.faces) {
        if (plain) {
          m.texture = static_cast<std::uint32_t>(paint);
          m.metres_per_repeat = static_cast<float>(repeat);
        }
        if (specular) make_specular(m);
      }
    }
  }

  /// Lamps on a jittered grid under the ceiling, each in a small housing whose underside glows.
  void addLamps() {
    const int n = lighting_.lamps;
    if (n <= 0) return;
    CounterRng rng(seed_, RandomStream::kLamps, 0);
    const Eigen::Vector3d& h = room_.half_extent;
    const int cols = std::max(1, static_cast<int>(std::lround(std::sqrt(n * h.x() / h.y()))));
    const int rows = (n + cols - 1) / cols;
    const double margin = 0.8;
    const Eigen::Vector3d housing_half =
        layout_.machine_hall ? Eigen::Vector3d(0.3, 0.3, 0.08) : Eigen::Vector3d(0.15, 0.15, 0.04);
    const double z = ceiling_z_ - lighting_.lamp_below_ceiling_m;
    const double cos_inner = std::cos(lighting_.spot_half_angle_deg * std::numbers::pi / 180.0);
    const double cos_outer =
        std::cos(std::min(179.0, lighting_.spot_half_angle_deg + lighting_.spot_edge_deg) * std::numbers::pi / 180.0);
    for (int i = 0; i < n; ++i) {
      const int cx = i % cols, cy = i / cols;
      for (int attempt = 0; attempt < 40; ++attempt) {
        const double jx = attempt == 0 ? 0.0 : rng.uniform(-0.45, 0.45);
        const double jy = attempt == 0 ? 0.0 : rng.uniform(-0.45, 0.45);
        const Eigen::Vector3d position(
            room_.center.x() - h.x() + margin + (cx + 0.5 + jx) * (2.0 * (h.x() - margin)) / cols,
            room_.center.y() - h.y() + margin + (cy + 0.5 + jy) * (2.0 * (h.y() - margin)) / rows, z);
        SceneBox housing;
        housing.label = "lamp";
        housing.half_extent = housing_half;
        housing.center = position + Eigen::Vector3d(0.0, 0.0, 0.03 + housing_half.z());
        if (housing.center.z() + housing_half.z() > ceiling_z_ - 0.01) continue;
        if (!isClear(housing)) continue;
        bool inside = false;
        for (const SceneBox& other : scene_.boxes)
          if (!other.interior && distanceToSolid(other, position) < 0.25 + housing_half.head<2>().norm()) inside = true;
        if (inside) continue;
        Lamp lamp;
        lamp.position = position;
        lamp.kind = lighting_.lamp_kind;
        lamp.intensity = lighting_.lamp_floor_level * (position.z() - floor_z_) * (position.z() - floor_z_);
        lamp.cos_inner = cos_inner;
        lamp.cos_outer = cos_outer;
        lamp.phase = static_cast<int>(scene_.lamps.size() % 3);
        paint(housing, static_cast<std::uint32_t>(pick(large_)), 1.0, 0.2);
        SurfaceMaterial& glow = housing.faces[4];  // the -z face: the underside
        glow.emission = static_cast<float>(lighting_.lamp_emission);
        glow.lamp = static_cast<std::int32_t>(scene_.lamps.size());
        glow.brightness = 0.0f;
        glow.reflectance = 0.0f;
        scene_.lamps.push_back(lamp);
        scene_.boxes.push_back(std::move(housing));
        break;
      }
    }
  }

  void addRoom() {
    const Bounds b = boundsOf(path_);
    const Eigen::Vector3d extent = b.max - b.min;
    const double margin = std::max(config_.wall_margin_m, config_.clearance_m);
    const double floor_z = b.min.z() - std::max(config_.floor_margin_m, config_.clearance_m);
    const double height = std::max(layout_.min_room.z(), b.max.z() - floor_z + config_.clearance_m + 1.0);
    SceneBox room;
    room.interior = true;
    room.label = "room";
    room.half_extent = 0.5 * Eigen::Vector3d(std::max(layout_.min_room.x(), extent.x() + 2.0 * margin),
                                             std::max(layout_.min_room.y(), extent.y() + 2.0 * margin), height);
    room.center = Eigen::Vector3d(0.5 * (b.min.x() + b.max.x()), 0.5 * (b.min.y() + b.max.y()), floor_z + 0.5 * height);
    const auto wall = static_cast<std::uint32_t>(pick(large_));
    paint(room, wall, layout_.wall_repeat_m, 0.95);
    // Floor, ceiling and each wall get their own photograph.
    for (int f = 0; f < 6; ++f) {
      SurfaceMaterial& m = room.faces[static_cast<std::size_t>(f)];
      m.texture = static_cast<std::uint32_t>(pick(large_));
      if (f == 4) m.metres_per_repeat = static_cast<float>(layout_.floor_repeat_m);
      if (f == 5) m.metres_per_repeat = static_cast<float>(layout_.ceiling_repeat_m);
    }
    floor_z_ = floor_z;
    ceiling_z_ = floor_z + height;
    room_ = room;
    scene_.boxes.push_back(room);
  }

  /// A random point on the floor inside the room, `inset` from the walls.
  Eigen::Vector2d floorPoint(double inset) {
    const Eigen::Vector3d& h = room_.half_extent;
    return {room_.center.x() + uniform(-h.x() + inset, h.x() - inset),
            room_.center.y() + uniform(-h.y() + inset, h.y() - inset)};
  }

  bool tryAdd(SceneBox box, std::size_t texture, double repeat_m) {
    if (!isClear(box)) return false;
    paint(box, static_cast<std::uint32_t>(texture), repeat_m, uniform(0.7, 1.0));
    scene_.boxes.push_back(std::move(box));
    return true;
  }

  static Eigen::Matrix3d yawRotation(double yaw) {
    return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }

  void addObject() {
    for (int attempt = 0; attempt < 60; ++attempt) {
      SceneBox box;
      box.label = "object";
      const double roll = uniform(0.0, 1.0);
      Eigen::Vector3d size;
      if (layout_.machine_hall) {
        if (roll < 0.45)
          size = {uniform(1.0, 4.0), uniform(1.0, 4.0), uniform(0.8, 3.5)};  // machine
        else if (roll < 0.65)
          size = {uniform(2.0, 6.0), uniform(0.5, 1.0), uniform(2.0, 5.0)};  // shelf
        else
          size = {uniform(0.4, 1.2), uniform(0.4, 1.2), uniform(0.4, 1.2)};  // crate
      } else {
        if (roll < 0.7)
          size = {uniform(0.4, 1.6), uniform(0.4, 1.2), uniform(0.3, 1.8)};  // block, table, box
        else
          size = {uniform(0.6, 2.0), uniform(0.3, 0.7), uniform(1.2, 2.4)};  // cabinet
      }
      box.half_extent = 0.5 * size;
      const bool axis_aligned = rng_.below(2) == 0;
      const double yaw =
          axis_aligned ? 0.5 * std::numbers::pi * static_cast<double>(rng_.below(4)) : uniform(0.0, std::numbers::pi);
      box.R_world_box = yawRotation(yaw);
      // A quarter of the objects are stacked on an earlier one.
      const bool stack = scene_.boxes.size() > 1 && rng_.below(4) == 0;
      if (stack) {
        const SceneBox& base = scene_.boxes[1 + rng_.below(scene_.boxes.size() - 1)];
        if (base.label != "object") continue;
        box.R_world_box = base.R_world_box * yawRotation(uniform(-0.4, 0.4));
        box.center = base.center + Eigen::Vector3d(uniform(-0.3, 0.3) * base.half_extent.x(),
                                                   uniform(-0.3, 0.3) * base.half_extent.y(),
                                                   base.half_extent.z() + box.half_extent.z());
      } else {
        const Eigen::Vector2d xy = floorPoint(box.half_extent.head<2>().norm());
        box.center = Eigen::Vector3d(xy.x(), xy.y(), floor_z_ + box.half_extent.z());
      }
      if (box.center.z() + box.half_extent.z() > ceiling_z_ - 0.2) continue;
      const bool big = size.maxCoeff() > 1.5;
      const bool pattern = !big && rng_.below(5) < 3;
      const std::size_t texture = pattern ? pick(small_) : pick(large_);
      const double repeat = pattern ? uniform(0.3, 0.6) : std::clamp(size.maxCoeff() * uniform(0.5, 1.0), 0.8, 4.0);
      if (tryAdd(std::move(box), texture, repeat)) return;
    }
  }

  /// A thin picture on a random wall, protruding 1-3 cm (distinct depths: no coplanar faces).
  void addPoster() {
    for (int attempt = 0; attempt < 30; ++attempt) {
      SceneBox box;
      box.label = "poster";
      const int wall = static_cast<int>(rng_.below(4));  // -x, +x, -y, +y
      const int axis = wall / 2;
      const double sign = wall % 2 == 1 ? 1.0 : -1.0;
      const double scale = layout_.machine_hall ? 2.0 : 1.0;
      const double width = uniform(0.5, 1.6) * scale;
      const double height = uniform(0.4, 1.2) * scale;
      const double thickness = uniform(0.03, 0.06);  // half of it inside the wall
      Eigen::Vector3d half;
      half[axis] = 0.5 * thickness;
      half[1 - axis] = 0.5 * width;
      half[2] = 0.5 * height;
      box.half_extent = half;
      const Eigen::Vector3d& h = room_.half_extent;
      Eigen::Vector3d c = room_.center;
      c[axis] += sign * h[axis];
      c[1 - axis] += uniform(-h[1 - axis] + half[1 - axis] + 0.1, h[1 - axis] - half[1 - axis] - 0.1);
      c[2] = floor_z_ +
             uniform(0.3 + half[2], std::max(0.4 + half[2], std::min(ceiling_z_ - floor_z_, 3.0 * scale) - half[2]));
      box.center = c;
      if (tryAdd(std::move(box), pick(large_), std::max(width, height) * uniform(0.6, 1.0))) return;
    }
  }

  /// Machine-hall columns on a 7 m grid, where the path leaves room for them.
  void addPillars() {
    const Eigen::Vector3d& h = room_.half_extent;
    const double spacing = 7.0;
    for (double x = -h.x() + spacing * 0.5; x < h.x(); x += spacing) {
      for (double y = -h.y() + spacing * 0.5; y < h.y(); y += spacing) {
        SceneBox box;
        box.label = "pillar";
        box.half_extent = Eigen::Vector3d(0.3, 0.3, 0.5 * (ceiling_z_ - floor_z_) - 0.01);
        box.center = room_.center + Eigen::Vector3d(x + uniform(-0.5, 0.5), y + uniform(-0.5, 0.5), 0.0);
        tryAdd(std::move(box), pick(large_), 1.5);
      }
    }
  }

  /// Beams under the machine-hall ceiling, across the room.
  void addBeams() {
    const Eigen::Vector3d& h = room_.half_extent;
    for (int i = 0; i < 6; ++i) {
      SceneBox box;
      box.label = "beam";
      const int axis = i % 2;
      Eigen::Vector3d half;
      half[axis] = h[axis] - 0.01;
      half[1 - axis] = uniform(0.15, 0.35);
      half[2] = uniform(0.2, 0.4);
      box.half_extent = half;
      Eigen::Vector3d c = room_.center;
      c[1 - axis] += uniform(-h[1 - axis] + 1.0, h[1 - axis] - 1.0);
      c[2] = ceiling_z_ - uniform(0.8, 2.5);
      box.center = c;
      tryAdd(std::move(box), pick(large_), 2.0);
    }
  }

  const SceneConfig& config_;
  const LightingConfig& lighting_;
  const std::vector<Eigen::Vector3d>& path_;
  const TextureLibrary& textures_;
  std::uint64_t seed_;
  CounterRng rng_;
  Layout layout_;
  std::vector<std::size_t> large_, small_;
  Eigen::Vector3d light_;
  Scene scene_;
  SceneBox room_;
  double floor_z_ = 0.0;
  double ceiling_z_ = 0.0;
};

}  // namespace

SceneKind resolveSceneKind(SceneKind kind, const std::vector<Eigen::Vector3d>& path) {
  if (kind != SceneKind::kAuto) return kind;
  const Bounds b = boundsOf(path);
  const Eigen::Vector3d extent = b.max - b.min;
  return std::max(extent.x(), extent.y()) > 9.0 ? SceneKind::kMachineHall : SceneKind::kViconRoom;
}

void addPaintTextures(const MaterialConfig& config, std::uint64_t seed, TextureLibrary& textures) {
  if (config.plain_share <= 0.0) return;
  // Paint colours from dark grey to off-white, as halls and offices are painted.
  constexpr int kPaints = 6;
  for (int i = 0; i < kPaints; ++i) {
    const double level = 0.25 + 0.55 * i / (kPaints - 1);
    textures.add(makePaintTexture(256, seed, static_cast<std::uint64_t>(i), level, config.plain_noise),
                 fmt::format("paint{}", i), TextureKind::kPaint);
  }
}

Scene buildScene(const SceneConfig& config, const std::vector<Eigen::Vector3d>& path, const TextureLibrary& textures,
                 std::uint64_t seed, const LightingConfig& lighting) {
  if (path.empty()) throw std::invalid_argument("buildScene: empty path");
  Layout layout;
  if (resolveSceneKind(config.kind, path) == SceneKind::kMachineHall) {
    layout.machine_hall = true;
    layout.min_room = Eigen::Vector3d(20.0, 20.0, 10.0);
    layout.wall_repeat_m = 4.5;
    layout.floor_repeat_m = 3.5;
    layout.ceiling_repeat_m = 6.0;
    layout.objects = 90;
    layout.posters = 24;
  }
  if (config.object_count > 0) layout.objects = config.object_count;
  if (config.poster_count >= 0) layout.posters = config.poster_count;
  Builder builder(config, path, textures, seed, layout, lighting);
  return builder.build();
}

}  // namespace supervins::sim

#include "supervins/sim/lightmap.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace supervins::sim {

namespace {

/// Shadow rays start this far off the surface, towards the lamp's side, so a face never shadows itself.
constexpr double kSurfaceOffset = 1e-3;
/// Irradiance is capped as if no surface came closer to a lamp than this [m].
constexpr double kMinLampDistance = 0.15;
constexpr int kMaxTexelsPerSide = 1024;

/// A solid box in the frame the shadow test works in.
struct Occluder {
  Eigen::Matrix3d R_box_world;
  Eigen::Vector3d center;
  Eigen::Vector3d half_extent;
  double radius;
};

/// True when the segment from `origin` to `origin + length * direction` (unit) passes through
/// a solid box other than the interior room.
bool blocked(const std::vector<Occluder>& occluders, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
             double length) {
  for (const Occluder& o : occluders) {
    // Bounding sphere against the segment first.
    const Eigen::Vector3d to_centre = o.center - origin;
    const double along = std::clamp(to_centre.dot(direction), 0.0, length);
    if ((to_centre - along * direction).squaredNorm() > o.radius * o.radius) continue;
    const Eigen::Vector3d p = o.R_box_world * (origin - o.center);
    const Eigen::Vector3d d = o.R_box_world * direction;
    const auto [t_near, t_far] = slabInterval(p, d, o.half_extent);
    if (t_near <= t_far && t_far > 0.0 && t_near < length) return true;
  }
  return false;
}

}  // namespace

SceneLightmaps SceneLightmaps::bake(const Scene& scene, double texel_m, bool shadows, int threads) {
  SceneLightmaps maps;
  if (scene.lamps.empty()) return maps;
  if (!(texel_m > 0.0)) throw std::invalid_argument("SceneLightmaps::bake: texel size must be positive");
  maps.lamps_ = scene.lamps.size();
  std::vector<Occluder> occluders;
  for (const SceneBox& box : scene.boxes)
    if (!box.interior)
      occluders.push_back({box.R_world_box.transpose(), box.center, box.half_extent, box.half_extent.norm()});

  // The texel grid of every face.
  std::size_t texels = 0;
  maps.faces_.resize(6 * scene.boxes.size());
  for (std::size_t b = 0; b < scene.boxes.size(); ++b) {
    for (int f = 0; f < 6; ++f) {
      const int k = f / 2;
      const double size_a = 2.0 * scene.boxes[b].half_extent[(k + 1) % 3];
      const double size_b = 2.0 * scene.boxes[b].half_extent[(k + 2) % 3];
      Face& face = maps.faces_[6 * b + static_cast<std::size_t>(f)];
      face.width = std::clamp(static_cast<int>(std::ceil(size_a / texel_m)), 1, kMaxTexelsPerSide);
      face.height = std::clamp(static_cast<int>(std::ceil(size_b / texel_m)), 1, kMaxTexelsPerSide);
      face.inv_texel_a = static_cast<float>(face.width / size_a);
      face.inv_texel_b = static_cast<float>(face.height / size_b);
      face.offset = texels;
      texels += static_cast<std::size_t>(face.width) * static_cast<std::size_t>(face.height);
    }
  }
  maps.per_lamp_.assign(texels * maps.lamps_, 0.0f);
  maps.combined_.assign(texels, 0.0f);

  const int face_count = static_cast<int>(maps.faces_.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int fi = 0; fi < face_count; ++fi) {
    const std::size_t b = static_cast<std::size_t>(fi) / 6;
    const int f = fi % 6;
    const SceneBox& box = scene.boxes[b];
    const Face& face = maps.faces_[static_cast<std::size_t>(fi)];
    const int k = f / 2, a = (k + 1) % 3, c = (k + 2) % 3;
    const Eigen::Vector3d normal = box.faceNormal(f);
    const double side = (f % 2 == 1 ? 1.0 : -1.0) * box.half_extent[k];
    for (int y = 0; y < face.height; ++y) {
      for (int x = 0; x < face.width; ++x) {
        Eigen::Vector3d p_box;
        p_box[k] = side;
        p_box[a] = -box.half_extent[a] + (x + 0.5) / face.inv_texel_a;
        p_box[c] = -box.half_extent[c] + (y + 0.5) / face.inv_texel_b;
        const Eigen::Vector3d p = box.center + box.R_world_box * p_box + kSurfaceOffset * normal;
        float* out =
            maps.per_lamp_.data() + (face.offset + static_cast<std::size_t>(y) * static_cast<std::size_t>(face.width) +
                                     static_cast<std::size_t>(x)) *
                                        maps.lamps_;
        for (std::size_t l = 0; l < scene.lamps.size(); ++l) {
          const Lamp& lamp = scene.lamps[l];
          const Eigen::Vector3d to_lamp = lamp.position - p;
          const double distance = to_lamp.norm();
          if (!(distance > 0.0)) continue;
          const Eigen::Vector3d direction = to_lamp / distance;
          const double cos_incidence = normal.dot(direction);
          if (cos_incidence <= 0.0) continue;
          const double cone = lamp.coneFactor(-direction);
          if (cone <= 0.0) continue;
          if (shadows && blocked(occluders, p, direction, distance)) continue;
          const double r = std::max(distance, kMinLampDistance);
          out[l] = static_cast<float>(lamp.intensity * cone * cos_incidence / (r * r));
        }
      }
    }
  }
  return maps;
}

void SceneLightmaps::combine(std::span<const double> levels) {
  if (levels.size() != lamps_) throw std::invalid_argument("SceneLightmaps::combine: one level per lamp");
  // Lamps whose level does not change (most frames of most sequences) leave the map as it is.
  if (levels_.size() == lamps_ && std::equal(levels.begin(), levels.end(), levels_.begin())) return;
  levels_.assign(levels.begin(), levels.end());
  weights_.resize(lamps_);
  for (std::size_t l = 0; l < lamps_; ++l) weights_[l] = static_cast<float>(levels[l]);
  const float* weights = weights_.data();
  const std::size_t n = combined_.size();
  const float* in = per_lamp_.data();
  for (std::size_t i = 0; i < n; ++i) {
    float sum = 0.0f;
    for (std::size_t l = 0; l < lamps_; ++l) sum += weights[l] * in[i * lamps_ + l];
    combined_[i] = sum;
  }
}

}  // namespace supervins::sim

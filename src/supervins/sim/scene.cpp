#include "supervins/sim/scene.h"

#include <cmath>
#include <limits>

namespace supervins::sim {

double Scene::clearance(const Eigen::Vector3d& p_world) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& box : boxes) {
    const Eigen::Vector3d p = box.R_world_box.transpose() * (p_world - box.center);
    if (box.interior) {
      best = std::min(best, (box.half_extent - p.cwiseAbs()).minCoeff());
    } else {
      const Eigen::Vector3d outside = (p.cwiseAbs() - box.half_extent);
      const double distance =
          outside.maxCoeff() > 0.0 ? outside.cwiseMax(0.0).norm() : outside.maxCoeff();  // negative inside
      best = std::min(best, distance);
    }
  }
  return best;
}

std::optional<RayHit> Scene::intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
  const Eigen::Vector3d d_world = direction.normalized();
  std::optional<RayHit> best;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const SceneBox& box = boxes[i];
    const Eigen::Vector3d o = box.R_world_box.transpose() * (origin - box.center);
    const Eigen::Vector3d d = box.R_world_box.transpose() * d_world;
    const auto [t_near, t_far] = slabInterval(o, d, box.half_extent);
    if (t_near > t_far) continue;
    const double t = box.interior ? t_far : t_near;
    if (!(t > 0.0)) continue;
    if (best && t >= best->distance) continue;
    const Eigen::Vector3d p = o + t * d;
    // The face is the one the point lies on: the axis where |p_k| / h_k is largest.
    int axis = 0;
    double ratio = -1.0;
    for (int k = 0; k < 3; ++k) {
      const double r = std::abs(p[k]) / box.half_extent[k];
      if (r > ratio) {
        ratio = r;
        axis = k;
      }
    }
    RayHit hit;
    hit.distance = t;
    hit.box = i;
    hit.face = 2 * axis + (p[axis] > 0.0 ? 1 : 0);
    hit.surface_uv = faceCoordinates(p, box.half_extent, hit.face);
    best = hit;
  }
  return best;
}

}  // namespace supervins::sim

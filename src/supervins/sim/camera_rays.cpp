#include "supervins/sim/camera_rays.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/LU>

#include "supervins/sim/counter_rng.h"

namespace supervins::sim {

CameraRays::CameraRays(const camera::CameraModel& model) : width_(model.width()), height_(model.height()) {
  if (width_ <= 0 || height_ <= 0) throw std::invalid_argument("CameraRays: empty image");
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  for (auto* v : {&x, &y, &dx_du, &dx_dv, &dy_du, &dy_dv, &footprint, &ray_length, &jitter_phase_u, &jitter_phase_v})
    v->reserve(n);
  image_index.reserve(n);

  for (int ty = 0; ty < height_; ty += kTileSize) {
    for (int tx = 0; tx < width_; tx += kTileSize) {
      RayTile tile;
      tile.begin = static_cast<std::uint32_t>(x.size());
      Eigen::Vector3d axis_sum = Eigen::Vector3d::Zero();
      double max_pixel_angle = 0.0;
      for (int v = ty; v < std::min(ty + kTileSize, height_); ++v) {
        for (int u = tx; u < std::min(tx + kTileSize, width_); ++u) {
          const Eigen::Vector3d ray = model.unproject(Eigen::Vector2d(u, v));
          if (!(ray.z() > 1e-6))
            throw std::invalid_argument(
                fmt::format("CameraRays: pixel ({}, {}) looks backwards; only cameras with a "
                            "field of view below 180 degrees are supported",
                            u, v));
          const Eigen::Vector3d d = ray / ray.z();
          // d(uv)/d(x, y) on the z = 1 plane is the left 2x2 of the projection Jacobian; its
          // inverse maps pixel offsets to ray offsets.
          Eigen::Vector2d uv;
          Eigen::Matrix<double, 2, 3> J;
          model.project(d, uv, &J);
          const Eigen::Matrix2d J_pixel_from_plane = J.leftCols<2>();
          const Eigen::Matrix2d J_plane_from_pixel = J_pixel_from_plane.inverse();
          const double area = std::abs(J_plane_from_pixel.determinant());
          const double length = d.norm();
          image_index.push_back(static_cast<std::uint32_t>(v * width_ + u));
          x.push_back(static_cast<float>(d.x()));
          y.push_back(static_cast<float>(d.y()));
          dx_du.push_back(static_cast<float>(J_plane_from_pixel(0, 0)));
          dx_dv.push_back(static_cast<float>(J_plane_from_pixel(0, 1)));
          dy_du.push_back(static_cast<float>(J_plane_from_pixel(1, 0)));
          dy_dv.push_back(static_cast<float>(J_plane_from_pixel(1, 1)));
          footprint.push_back(static_cast<float>(std::sqrt(area / length)));
          ray_length.push_back(static_cast<float>(length));
          const std::uint64_t hash = mix64(static_cast<std::uint64_t>(v * width_ + u) + 0x5DEECE66DULL);
          jitter_phase_u.push_back(static_cast<float>(hash >> 40) * 0x1.0p-24f);
          jitter_phase_v.push_back(static_cast<float>((hash >> 16) & 0xFFFFFF) * 0x1.0p-24f);
          axis_sum += d / length;
          // Angular size of the pixel: its footprint at unit range.
          max_pixel_angle = std::max(max_pixel_angle, std::sqrt(area / (length * length * length)));
        }
      }
      tile.count = static_cast<std::uint32_t>(x.size()) - tile.begin;
      const Eigen::Vector3d axis = axis_sum.normalized();
      double max_angle = 0.0;
      for (std::uint32_t i = tile.begin; i < tile.begin + tile.count; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(x[i], y[i], 1.0).normalized();
        max_angle = std::max(max_angle, std::acos(std::clamp(d.dot(axis), -1.0, 1.0)));
      }
      // Jittered samples move a ray by up to half a pixel diagonally: widen by one pixel.
      const double half_angle = max_angle + max_pixel_angle;
      tile.axis = axis.cast<float>();
      tile.cos_half_angle = static_cast<float>(std::cos(half_angle));
      tile.sin_half_angle = static_cast<float>(std::sin(half_angle));
      tiles_.push_back(tile);
    }
  }
}

}  // namespace supervins::sim

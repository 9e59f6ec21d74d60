#pragma once
// The viewing ray of every pixel of a camera, computed once through its projection model
// (distortion included), so that per frame the renderer only rotates rays. Pixels are stored
// tile by tile (16 x 16): a tile's rays are contiguous for the vectorised intersection loops,
// and each tile has a bounding cone for culling boxes it cannot see.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "supervins/camera/camera_model.h"

namespace supervins::sim {

struct RayTile {
  std::uint32_t begin = 0;  ///< first pixel of the tile in the tile-major arrays
  std::uint32_t count = 0;
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ();  ///< unit cone axis, camera frame
  float cos_half_angle = 1.0f;
  float sin_half_angle = 0.0f;
};

class CameraRays {
 public:
  static constexpr int kTileSize = 16;

  explicit CameraRays(const camera::CameraModel& model);

  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<RayTile>& tiles() const { return tiles_; }

  // Per pixel, tile-major. The ray of pixel centre (u, v) is (x, y, 1) in the camera frame;
  // the ray of (u + du, v + dv) is (x + dx_du du + dx_dv dv, y + ..., 1) to second order.
  std::vector<std::uint32_t> image_index;  ///< row-major index of the pixel in the image
  std::vector<float> x, y;
  std::vector<float> dx_du, dx_dv, dy_du, dy_dv;
  /// sqrt(A / |d|): the pixel's footprint on a fronto-parallel surface at depth 1 [m], where A
  /// is its area on the normalised plane and |d| = |(x, y, 1)|.
  std::vector<float> footprint;
  /// |(x, y, 1)|, to turn (n . d) into the cosine of the incidence angle.
  std::vector<float> ray_length;
  /// Per-pixel phases in [0, 1) of the sub-pixel jitter sequence (a fixed hash of the pixel).
  std::vector<float> jitter_phase_u, jitter_phase_v;

 private:
  int width_;
  int height_;
  std::vector<RayTile> tiles_;
};

}  // namespace supervins::sim

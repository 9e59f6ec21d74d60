#pragma once
// Lamp light baked onto the scene's surfaces. Lamps and boxes do not move, so the irradiance a
// lamp gives each surface point (intensity x cone x cos(incidence) / distance^2, times 0 where
// a shadow ray to the lamp is blocked by a box) is computed once per texel of a grid on every
// box face and stored per lamp. Per frame only the lamps' levels change: combine() weights the
// per-lamp maps into one, and the renderer samples it bilinearly at each hit. This keeps hard
// shadows from every lamp at the cost of one texture lookup per pixel (shadow rays per pixel
// and sub-frame would cost lamps x boxes slab tests per pixel), with shadow edges resolved to
// the texel spacing (8 cm by default: real lamps are not points either, and their shadows have
// penumbras of that order at a few metres).

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "supervins/sim/lighting.h"
#include "supervins/sim/scene.h"

namespace supervins::sim {

class SceneLightmaps {
 public:
  /// An empty set: no lamps.
  SceneLightmaps() = default;

  /// Bakes every lamp of `scene` onto every face of every box. Deterministic for any thread count.
  static SceneLightmaps bake(const Scene& scene, double texel_m, bool shadows, int threads);

  bool empty() const { return lamps_ == 0; }
  std::size_t lampCount() const { return lamps_; }
  std::size_t texelCount() const { return combined_.size(); }

  /// Weights the per-lamp maps with this frame's levels (one per lamp) into the combined map.
  void combine(std::span<const double> levels);

  /// Combined irradiance at a point of face `face` of box `box`, given in metres from the
  /// face's lower corner along its two in-face axes (faceCoordinates); bilinear.
  float irradiance(std::size_t box, int face, float a_m, float b_m) const {
    const Face& f = faces_[6 * box + static_cast<std::size_t>(face)];
    return bilinear(combined_.data() + f.offset, 1, f, a_m, b_m);
  }
  /// One lamp's irradiance at that point (bilinear), before the frame's level.
  float lampIrradiance(std::size_t box, int face, float a_m, float b_m, std::size_t lamp) const {
    const Face& f = faces_[6 * box + static_cast<std::size_t>(face)];
    return bilinear(per_lamp_.data() + f.offset * lamps_ + lamp, lamps_, f, a_m, b_m);
  }

 private:
  struct Face {
    int width = 1, height = 1;
    float inv_texel_a = 1.0f, inv_texel_b = 1.0f;  ///< texels per metre along the two axes
    std::size_t offset = 0;                        ///< first texel
  };

  static float bilinear(const float* data, std::size_t stride, const Face& f, float a_m, float b_m) {
    const float x = std::clamp(a_m * f.inv_texel_a - 0.5f, 0.0f, static_cast<float>(f.width - 1));
    const float y = std::clamp(b_m * f.inv_texel_b - 0.5f, 0.0f, static_cast<float>(f.height - 1));
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const int x1 = std::min(x0 + 1, f.width - 1), y1 = std::min(y0 + 1, f.height - 1);
    const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
    auto at = [&](int xx, int yy) {
      return data[(static_cast<std::size_t>(yy) * static_cast<std::size_t>(f.width) + static_cast<std::size_t>(xx)) *
                  stride];
    };
    const float top = at(x0, y0) + ax * (at(x1, y0) - at(x0, y0));
    const float bottom = at(x0, y1) + ax * (at(x1, y1) - at(x0, y1));
    return top + ay * (bottom - top);
  }

  std::vector<Face> faces_;      ///< 6 per box
  std::vector<float> per_lamp_;  ///< texel-major, lamp-minor
  std::vector<float> combined_;
  std::vector<double> levels_;  ///< the levels combined_ holds (empty before the first combine)
  std::vector<float> weights_;  // scratch
  std::size_t lamps_ = 0;
};

}  // namespace supervins::sim

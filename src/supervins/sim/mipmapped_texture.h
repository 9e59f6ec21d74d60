#pragma once
// A square power-of-two texture with its full mip pyramid, sampled trilinearly with mirrored
// repeat. The renderer picks the level from each ray's footprint on the surface, so distant or
// grazing surfaces are pre-filtered instead of point-sampled: no aliasing shimmer as the camera
// moves. Mirrored repeat makes any photograph tile without seams.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace supervins::sim {

class MipmappedTexture {
 public:
  /// `base`: a CV_32FC1 square image with a power-of-two side; values are reflectances.
  explicit MipmappedTexture(const cv::Mat& base);

  int size() const { return sizes_.front(); }
  int levels() const { return static_cast<int>(sizes_.size()); }
  float texel(int level, int x, int y) const {
    return data_[offsets_[static_cast<std::size_t>(level)] +
                 static_cast<std::size_t>(y) * static_cast<std::size_t>(sizes_[static_cast<std::size_t>(level)]) +
                 static_cast<std::size_t>(x)];
  }
  /// Mean reflectance (the 1x1 level).
  float mean() const { return data_.back(); }

  /// Trilinear sample. (u, v) are in texture widths (1 = the whole image); `lod` is log2 of the
  /// footprint in level-0 texels (0 or less: full resolution).
  float sample(float u, float v, float lod) const {
    const float max_lod = static_cast<float>(sizes_.size() - 1);
    lod = std::clamp(lod, 0.0f, max_lod);
    const int level = std::min(static_cast<int>(lod), static_cast<int>(sizes_.size()) - 1);
    const float blend = lod - static_cast<float>(level);
    const float fine = bilinear(level, u, v);
    if (blend <= 0.0f || level + 1 >= static_cast<int>(sizes_.size())) return fine;
    return fine + blend * (bilinear(level + 1, u, v) - fine);
  }

 private:
  static int mirror(int i, int n) {
    const int m = i & (2 * n - 1);  // period 2n; works for negative i (two's complement)
    return m < n ? m : 2 * n - 1 - m;
  }

  float bilinear(int level, float u, float v) const {
    const auto l = static_cast<std::size_t>(level);
    const int n = sizes_[l];
    const float x = u * static_cast<float>(n) - 0.5f;
    const float y = v * static_cast<float>(n) - 0.5f;
    const float xf = std::floor(x);
    const float yf = std::floor(y);
    const float ax = x - xf;
    const float ay = y - yf;
    const int x0 = static_cast<int>(xf);
    const int y0 = static_cast<int>(yf);
    const int xa = mirror(x0, n), xb = mirror(x0 + 1, n);
    const float* row_a =
        data_.data() + offsets_[l] + static_cast<std::size_t>(mirror(y0, n)) * static_cast<std::size_t>(n);
    const float* row_b =
        data_.data() + offsets_[l] + static_cast<std::size_t>(mirror(y0 + 1, n)) * static_cast<std::size_t>(n);
    const float top = row_a[xa] + ax * (row_a[xb] - row_a[xa]);
    const float bottom = row_b[xa] + ax * (row_b[xb] - row_b[xa]);
    return top + ay * (bottom - top);
  }

  std::vector<float> data_;
  std::vector<std::size_t> offsets_;
  std::vector<int> sizes_;
};

}  // namespace supervins::sim

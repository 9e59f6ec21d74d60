#include "supervins/sim/mipmapped_texture.h"

#include <stdexcept>

#include <fmt/format.h>

namespace supervins::sim {

MipmappedTexture::MipmappedTexture(const cv::Mat& base) {
  if (base.type() != CV_32FC1 || base.rows != base.cols || base.rows < 1 || (base.rows & (base.rows - 1)) != 0)
    throw std::invalid_argument(
        fmt::format("MipmappedTexture: needs a square power-of-two CV_32FC1 image, got {}x{}", base.cols, base.rows));
  std::size_t total = 0;
  for (int n = base.rows; n >= 1; n /= 2) {
    offsets_.push_back(total);
    sizes_.push_back(n);
    total += static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  }
  data_.resize(total);
  const int n0 = base.rows;
  for (int y = 0; y < n0; ++y) {
    const float* src = base.ptr<float>(y);
    std::copy(src, src + n0, data_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y * n0)));
  }
  // Each level is the 2x2 box average of the one above: the exact area average over its texel.
  for (std::size_t l = 1; l < sizes_.size(); ++l) {
    const int n = sizes_[l];
    const int parent = sizes_[l - 1];
    const float* src = data_.data() + offsets_[l - 1];
    float* dst = data_.data() + offsets_[l];
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const float* a = src + static_cast<std::size_t>(2 * y) * static_cast<std::size_t>(parent) + 2 * x;
        const float* b = a + parent;
        dst[static_cast<std::size_t>(y) * static_cast<std::size_t>(n) + static_cast<std::size_t>(x)] =
            0.25f * (a[0] + a[1] + b[0] + b[1]);
      }
    }
  }
}

}  // namespace supervins::sim

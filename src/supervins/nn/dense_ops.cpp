#include "supervins/nn/dense_ops.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace supervins::nn {

void maxPoolSame(const float* in, float* out, float* tmp, int h, int w, int radius) {
  // Separable: the maximum over a square is the maximum of row maxima. Both passes are written
  // as whole-row operations so that the compiler vectorises them.
  for (int y = 0; y < h; ++y) {
    const float* row = in + static_cast<std::ptrdiff_t>(y) * w;
    float* dst = tmp + static_cast<std::ptrdiff_t>(y) * w;
    std::copy(row, row + w, dst);
    for (int k = 1; k <= radius; ++k) {
      for (int x = 0; x + k < w; ++x) dst[x] = std::max(dst[x], row[x + k]);
      for (int x = k; x < w; ++x) dst[x] = std::max(dst[x], row[x - k]);
    }
  }
  for (int y = 0; y < h; ++y) {
    float* dst = out + static_cast<std::ptrdiff_t>(y) * w;
    const int y0 = std::max(0, y - radius), y1 = std::min(h - 1, y + radius);
    std::copy(tmp + static_cast<std::ptrdiff_t>(y0) * w, tmp + static_cast<std::ptrdiff_t>(y0 + 1) * w, dst);
    for (int yy = y0 + 1; yy <= y1; ++yy) {
      const float* src = tmp + static_cast<std::ptrdiff_t>(yy) * w;
      for (int x = 0; x < w; ++x) dst[x] = std::max(dst[x], src[x]);
    }
  }
}

void simpleNms(const float* scores, float* out, float* work, int h, int w, int radius) {
  const std::size_t n = static_cast<std::size_t>(h) * static_cast<std::size_t>(w);
  float* tmp = work;
  float* pooled = work + n;
  float* max_mask = work + 2 * n;  // 0/1 floats
  float* supp = work + 3 * n;
  float* supp_scores = work + 4 * n;
  maxPoolSame(scores, pooled, tmp, h, w, radius);
  for (std::size_t i = 0; i < n; ++i) max_mask[i] = scores[i] == pooled[i] ? 1.f : 0.f;
  for (int iteration = 0; iteration < 2; ++iteration) {
    maxPoolSame(max_mask, supp, tmp, h, w, radius);
    for (std::size_t i = 0; i < n; ++i) supp_scores[i] = supp[i] > 0.f ? 0.f : scores[i];
    maxPoolSame(supp_scores, pooled, tmp, h, w, radius);
    for (std::size_t i = 0; i < n; ++i) {
      const bool new_max = supp_scores[i] == pooled[i] && !(supp[i] > 0.f);
      if (new_max) max_mask[i] = 1.f;
    }
  }
  for (std::size_t i = 0; i < n; ++i) out[i] = max_mask[i] > 0.f ? scores[i] : 0.f;
}

void detectorScores(const float* logits, int hc, int wc, float* scores) {
  const int w = wc * 8;
  for (int cy = 0; cy < hc; ++cy) {
    for (int cx = 0; cx < wc; ++cx) {
      const float* l = logits + (static_cast<std::ptrdiff_t>(cy) * wc + cx) * 65;
      float m = l[0];
      for (int c = 1; c < 65; ++c) m = std::max(m, l[c]);
      float e[65];
      float sum = 0.f;
      for (int c = 0; c < 65; ++c) {
        e[c] = std::exp(l[c] - m);
        sum += e[c];
      }
      const float inv = 1.f / sum;
      for (int dy = 0; dy < 8; ++dy) {
        float* dst = scores + static_cast<std::ptrdiff_t>(cy * 8 + dy) * w + cx * 8;
        for (int dx = 0; dx < 8; ++dx) dst[dx] = e[dy * 8 + dx] * inv;
      }
    }
  }
}

void l2NormalizeRows(float* rows, std::int64_t count, int dim) {
  Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(rows, count, dim);
  for (std::int64_t i = 0; i < count; ++i) {
    const float norm = m.row(i).norm();
    m.row(i) /= std::max(norm, 1e-12f);
  }
}

namespace {

// PyTorch's grid_sampler_unnormalize.
inline float unnormalize(float g, int size, bool align_corners) {
  return align_corners ? ((g + 1.f) / 2.f) * static_cast<float>(size - 1)
                       : ((g + 1.f) * static_cast<float>(size) - 1.f) / 2.f;
}

inline void accumulate(const float* map, int h, int w, int c, int x, int y, float weight, float* out) {
  if (x < 0 || y < 0 || x >= w || y >= h) return;
  const float* p = map + (static_cast<std::ptrdiff_t>(y) * w + x) * c;
  for (int k = 0; k < c; ++k) out[k] += weight * p[k];
}

// Cubic convolution coefficients with A = -0.75 (PyTorch's get_cubic_upsample_coefficients).
inline void cubicCoefficients(float t, float coeffs[4]) {
  constexpr float A = -0.75f;
  const auto c1 = [](float x) { return ((A + 2) * x - (A + 3)) * x * x + 1; };
  const auto c2 = [](float x) { return ((A * x - 5 * A) * x + 8 * A) * x - 4 * A; };
  coeffs[0] = c2(t + 1.f);
  coeffs[1] = c1(t);
  coeffs[2] = c1(1.f - t);
  coeffs[3] = c2(2.f - t);
}

}  // namespace

void gridSampleBilinear(const float* map, int h, int w, int c, float gx, float gy, bool align_corners, float* out) {
  const float ix = unnormalize(gx, w, align_corners);
  const float iy = unnormalize(gy, h, align_corners);
  const int x0 = static_cast<int>(std::floor(ix));
  const int y0 = static_cast<int>(std::floor(iy));
  const float tx = ix - static_cast<float>(x0), ty = iy - static_cast<float>(y0);
  std::fill(out, out + c, 0.f);
  accumulate(map, h, w, c, x0, y0, (1.f - tx) * (1.f - ty), out);
  accumulate(map, h, w, c, x0 + 1, y0, tx * (1.f - ty), out);
  accumulate(map, h, w, c, x0, y0 + 1, (1.f - tx) * ty, out);
  accumulate(map, h, w, c, x0 + 1, y0 + 1, tx * ty, out);
}

void gridSampleNearest(const float* map, int h, int w, int c, float gx, float gy, float* out) {
  const int x = static_cast<int>(std::nearbyint(unnormalize(gx, w, false)));
  const int y = static_cast<int>(std::nearbyint(unnormalize(gy, h, false)));
  std::fill(out, out + c, 0.f);
  accumulate(map, h, w, c, x, y, 1.f, out);
}

void gridSampleBicubic(const float* map, int h, int w, int c, float gx, float gy, float* out) {
  const float ix = unnormalize(gx, w, false);
  const float iy = unnormalize(gy, h, false);
  const float fx = std::floor(ix), fy = std::floor(iy);
  float cx[4], cy[4];
  cubicCoefficients(ix - fx, cx);
  cubicCoefficients(iy - fy, cy);
  std::fill(out, out + c, 0.f);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i)
      accumulate(map, h, w, c, static_cast<int>(fx) - 1 + i, static_cast<int>(fy) - 1 + j, cx[i] * cy[j], out);
}

}  // namespace supervins::nn

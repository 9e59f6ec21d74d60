#include "supervins/nn/sequence_ops.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

namespace supervins::nn {

namespace {
using RowBlock =
    Eigen::Map<Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0, Eigen::OuterStride<>>;
using Row = Eigen::Map<Eigen::Array<float, 1, Eigen::Dynamic>>;
using ConstRow = Eigen::Map<const Eigen::Array<float, 1, Eigen::Dynamic>>;
}  // namespace

void layerNormRows(float* x, std::int64_t rows, int cols, std::int64_t ld, const float* gamma, const float* beta,
                   float eps) {
  const ConstRow g(gamma, cols), b(beta, cols);
  for (std::int64_t r = 0; r < rows; ++r) {
    Row v(x + r * ld, cols);
    const float mean = v.mean();
    const float var = (v - mean).square().mean();
    v = (v - mean) * (1.f / std::sqrt(var + eps)) * g + b;
  }
}

void geluRows(float* x, std::int64_t rows, int cols, std::int64_t ld) {
  constexpr float kInvSqrt2 = 0.70710678118654752440f;
  for (std::int64_t r = 0; r < rows; ++r) {
    Row v(x + r * ld, cols);
    v = 0.5f * v * (1.f + (v * kInvSqrt2).erf());
  }
}

void softmaxRows(float* x, std::int64_t rows, int cols, int padded_cols, std::int64_t ld) {
  for (std::int64_t r = 0; r < rows; ++r) {
    Row v(x + r * ld, cols);
    v = (v - v.maxCoeff()).exp();
    v *= 1.f / v.sum();
    std::fill(x + r * ld + cols, x + r * ld + padded_cols, 0.f);
  }
}

void logSoftmaxRows(const float* x, std::int64_t rows, int cols, std::int64_t ld, float* out, std::int64_t ld_out) {
  for (std::int64_t r = 0; r < rows; ++r) {
    const ConstRow v(x + r * ld, cols);
    Row o(out + r * ld_out, cols);
    const float max = v.maxCoeff();
    const float lse = std::log((v - max).exp().sum());
    o = v - max - lse;
  }
}

void logSoftmaxColumns(const float* x, std::int64_t rows, int cols, std::int64_t ld, float* out, std::int64_t ld_out) {
  const Eigen::Map<const Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0, Eigen::OuterStride<>>
      m(x, rows, cols, Eigen::OuterStride<>(ld));
  RowBlock o(out, rows, cols, Eigen::OuterStride<>(ld_out));
  const Eigen::Array<float, 1, Eigen::Dynamic> max = m.colwise().maxCoeff();
  Eigen::Array<float, 1, Eigen::Dynamic> sum = Eigen::Array<float, 1, Eigen::Dynamic>::Zero(cols);
  for (std::int64_t r = 0; r < rows; ++r) sum += (m.row(r) - max).exp();
  const Eigen::Array<float, 1, Eigen::Dynamic> offset = max + sum.log();
  for (std::int64_t r = 0; r < rows; ++r) o.row(r) = m.row(r) - offset;
}

float logSigmoid(float x) {
  return std::min(x, 0.f) - std::log1p(std::exp(-std::abs(x)));
}
float sigmoid(float x) {
  return 1.f / (1.f + std::exp(-x));
}

void splitHeads(const float* src, std::int64_t rows, std::int64_t ld, int heads, int head_dim, float* dst,
                std::int64_t head_stride, const float* cos, const float* sin) {
  for (int h = 0; h < heads; ++h) {
    for (std::int64_t r = 0; r < rows; ++r) {
      const float* s = src + r * ld + static_cast<std::int64_t>(h) * head_dim;
      float* o = dst + h * head_stride + r * head_dim;
      if (cos == nullptr) {
        std::copy(s, s + head_dim, o);
        continue;
      }
      const float* c = cos + r * head_dim;
      const float* sn = sin + r * head_dim;
      for (int j = 0; j < head_dim; j += 2) {
        const float a = s[j], b = s[j + 1];
        o[j] = a * c[j] - b * sn[j];
        o[j + 1] = b * c[j + 1] + a * sn[j + 1];
      }
    }
  }
}

void mergeHeads(const float* src, std::int64_t rows, int heads, int head_dim, std::int64_t head_stride, float* dst,
                std::int64_t ld) {
  for (std::int64_t r = 0; r < rows; ++r) {
    for (int h = 0; h < heads; ++h) {
      const float* s = src + h * head_stride + r * head_dim;
      std::copy(s, s + head_dim, dst + r * ld + static_cast<std::int64_t>(h) * head_dim);
    }
  }
}

}  // namespace supervins::nn

#pragma once
// Row-wise operations of the transformer on row-major [rows x cols] float blocks with a leading
// dimension, on Eigen (vectorised exp/erf). Each follows PyTorch's definition exactly (same
// formula and epsilon) so that the parity tests can hold 1e-4.

#include <cstdint>

namespace supervins::nn {

/// LayerNorm over each row: (x - mean) / sqrt(var + eps) * gamma + beta, biased variance.
void layerNormRows(float* x, std::int64_t rows, int cols, std::int64_t ld, const float* gamma, const float* beta,
                   float eps = 1e-5f);
/// Exact GELU, 0.5 x (1 + erf(x / sqrt 2)), in place.
void geluRows(float* x, std::int64_t rows, int cols, std::int64_t ld);
/// Softmax over the first `cols` entries of each row; entries [cols, padded_cols) are set to 0.
/// (LightGlue uses RowSoftmax, oneDNN's primitive; this Eigen loop is its benchmark baseline.)
void softmaxRows(float* x, std::int64_t rows, int cols, int padded_cols, std::int64_t ld);
/// log-softmax over rows (`out` may alias nothing; `x` unchanged) and over columns.
void logSoftmaxRows(const float* x, std::int64_t rows, int cols, std::int64_t ld, float* out, std::int64_t ld_out);
void logSoftmaxColumns(const float* x, std::int64_t rows, int cols, std::int64_t ld, float* out, std::int64_t ld_out);
/// log(sigmoid(x)), computed stably as min(x, 0) - log1p(exp(-|x|)).
float logSigmoid(float x);
float sigmoid(float x);

/// Splits `heads` blocks of `head_dim` columns of each of `rows` rows (row r at src + r * ld) into
/// dense per-head matrices: dst[h * head_stride + r * head_dim + j] = src[r * ld + h * head_dim + j],
/// with LightGlue's rotary embedding applied on the way when `cos`/`sin` ([rows x head_dim]) are
/// given: t * cos + rotate_half(t) * sin, rotate_half mapping pairs (a, b) to (-b, a).
void splitHeads(const float* src, std::int64_t rows, std::int64_t ld, int heads, int head_dim, float* dst,
                std::int64_t head_stride, const float* cos = nullptr, const float* sin = nullptr);
/// The inverse of splitHeads without rotation: dst[r * ld + h * head_dim + j] = src[h * head_stride + ...].
void mergeHeads(const float* src, std::int64_t rows, int heads, int head_dim, std::int64_t head_stride, float* dst,
                std::int64_t ld);

}  // namespace supervins::nn

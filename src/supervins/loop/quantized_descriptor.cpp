#include "supervins/loop/quantized_descriptor.h"

#include <cmath>
#include <limits>

namespace supervins::loop {

float quantizeDescriptor(const float* x, int dimension, std::int8_t* q) {
  float max_abs = 0.0f;
  for (int i = 0; i < dimension; ++i) max_abs = std::fmax(max_abs, std::fabs(x[i]));
  if (!(max_abs > 0.0f) || !std::isfinite(max_abs)) {
    for (int i = 0; i < dimension; ++i) q[i] = 0;
    return 0.0f;
  }
  const float scale = max_abs / 127.0f;
  const float inverse = 127.0f / max_abs;
  for (int i = 0; i < dimension; ++i) {
    const float v = std::nearbyint(x[i] * inverse);
    q[i] = static_cast<std::int8_t>(std::fmax(-127.0f, std::fmin(127.0f, v)));
  }
  return scale;
}

std::int32_t dotInt8(const std::int8_t* a, const std::int8_t* b, int dimension) {
  // int16 products summed in int32: the compiler turns this into pmaddwd; the sum is exact.
  std::int32_t sum = 0;
  for (int i = 0; i < dimension; ++i) sum += static_cast<std::int16_t>(a[i]) * static_cast<std::int16_t>(b[i]);
  return sum;
}

float quantizedSquaredNorm(const std::int8_t* q, float scale, int dimension) {
  return scale * scale * static_cast<float>(dotInt8(q, q, dimension));
}

int nearestQuantizedCentroid(const std::int8_t* query, float query_scale, const std::int8_t* centroids,
                             const float* centroid_scales, const float* centroid_squared_norms, int count,
                             int dimension) {
  // |x - c|^2 = |x|^2 - 2 x.c + |c|^2; |x|^2 is the same for every centroid.
  int best = 0;
  float best_cost = std::numeric_limits<float>::infinity();
  for (int c = 0; c < count; ++c) {
    const auto dot =
        static_cast<float>(dotInt8(query, centroids + static_cast<std::ptrdiff_t>(c) * dimension, dimension));
    const float cost = centroid_squared_norms[c] - 2.0f * query_scale * centroid_scales[c] * dot;
    if (cost < best_cost) {
      best_cost = cost;
      best = c;
    }
  }
  return best;
}

}  // namespace supervins::loop

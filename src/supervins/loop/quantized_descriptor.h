#pragma once
// Descriptors and vocabulary centroids as int8 with one float scale each (x ~= scale * q).
//
// Why: a million-word vocabulary of 256-d floats is 1.1 GB, far too slow to load here and too
// big to ship; int8 makes it 4x smaller. Each vector gets its own scale (max |x| / 127), so the
// rounding error is at most 0.4 % of its largest component, far below the spacing of sibling
// centroids. The query is quantised the same way, so that the nearest-centroid search is an
// exact integer dot product: the same answer at training and at query time, on any machine.

#include <cstdint>

namespace supervins::loop {

/// q[i] = round(x[i] / scale) with scale = max|x| / 127 (0 for an all-zero vector).
float quantizeDescriptor(const float* x, int dimension, std::int8_t* q);

/// Sum of q_a[i] * q_b[i].
std::int32_t dotInt8(const std::int8_t* a, const std::int8_t* b, int dimension);

/// |scale * q|^2.
float quantizedSquaredNorm(const std::int8_t* q, float scale, int dimension);

/// Index of the centroid nearest (Euclidean) to the quantised query among `count` centroids
/// stored contiguously (`centroids` is count x dimension). Ties go to the lower index. The one
/// function both the trainer and the vocabulary use, so that a training descriptor descends the
/// tree exactly as it was split.
int nearestQuantizedCentroid(const std::int8_t* query, float query_scale, const std::int8_t* centroids,
                             const float* centroid_scales, const float* centroid_squared_norms, int count,
                             int dimension);

}  // namespace supervins::loop

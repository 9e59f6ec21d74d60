#pragma once
// Synthetic descriptors for the loop-closure tests: random unit vectors (like SuperPoint's
// L2-normalised descriptors) and noisy copies of them, as a second view of the same point.

#include <cstdint>
#include <random>

#include "supervins/loop/descriptor_kind.h"

namespace supervins::loop::synthetic {

/// n unit-norm descriptors with independent Gaussian components.
DescriptorMatrix randomDescriptors(int n, int dimension, std::mt19937_64& rng);

/// Each row plus N(0, sigma^2) per component, renormalised to unit length.
DescriptorMatrix perturbed(const DescriptorMatrix& descriptors, float sigma, std::mt19937_64& rng);

inline DescriptorKind syntheticKind(int dimension) {
  return {"synthetic", dimension};
}

}  // namespace supervins::loop::synthetic

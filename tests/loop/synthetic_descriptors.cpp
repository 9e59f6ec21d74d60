#include "synthetic_descriptors.h"

namespace supervins::loop::synthetic {

DescriptorMatrix randomDescriptors(int n, int dimension, std::mt19937_64& rng) {
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  DescriptorMatrix d(n, dimension);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < dimension; ++j) d(i, j) = gauss(rng);
    d.row(i).normalize();
  }
  return d;
}

DescriptorMatrix perturbed(const DescriptorMatrix& descriptors, float sigma, std::mt19937_64& rng) {
  std::normal_distribution<float> gauss(0.0f, sigma);
  DescriptorMatrix d = descriptors;
  for (Eigen::Index i = 0; i < d.rows(); ++i) {
    for (Eigen::Index j = 0; j < d.cols(); ++j) d(i, j) += gauss(rng);
    d.row(i).normalize();
  }
  return d;
}

}  // namespace supervins::loop::synthetic

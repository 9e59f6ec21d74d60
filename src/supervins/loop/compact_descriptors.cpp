#include "supervins/loop/compact_descriptors.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "supervins/loop/quantized_descriptor.h"

namespace supervins::loop {

std::string toString(DescriptorStorage storage) {
  return storage == DescriptorStorage::kFloat ? "float" : "int8";
}

CompactDescriptors CompactDescriptors::fromFloat(const DescriptorMatrix& descriptors, DescriptorStorage storage) {
  CompactDescriptors d;
  d.storage_ = storage;
  d.rows_ = static_cast<std::size_t>(descriptors.rows());
  d.dimension_ = static_cast<int>(descriptors.cols());
  const auto dim = static_cast<std::size_t>(d.dimension_);
  d.squared_norms_.resize(d.rows_);
  if (storage == DescriptorStorage::kFloat) {
    d.floats_.assign(descriptors.data(), descriptors.data() + d.rows_ * dim);
    for (std::size_t i = 0; i < d.rows_; ++i) d.squared_norms_[i] = descriptors.row(static_cast<Eigen::Index>(i)).squaredNorm();
    return d;
  }
  d.int8_.resize(d.rows_ * dim);
  d.scales_.resize(d.rows_);
  for (std::size_t i = 0; i < d.rows_; ++i) {
    std::int8_t* q = d.int8_.data() + i * dim;
    d.scales_[i] = quantizeDescriptor(descriptors.data() + i * dim, d.dimension_, q);
    d.squared_norms_[i] = quantizedSquaredNorm(q, d.scales_[i], d.dimension_);
  }
  return d;
}

CompactDescriptors CompactDescriptors::fromInt8(std::vector<std::int8_t> values, std::vector<float> scales,
                                                int dimension) {
  if (dimension < 1 || values.size() != scales.size() * static_cast<std::size_t>(dimension)) {
    throw std::invalid_argument(fmt::format("CompactDescriptors::fromInt8: {} values for {} scales of {}-d descriptors",
                                            values.size(), scales.size(), dimension));
  }
  CompactDescriptors d;
  d.storage_ = DescriptorStorage::kInt8;
  d.rows_ = scales.size();
  d.dimension_ = dimension;
  d.int8_ = std::move(values);
  d.scales_ = std::move(scales);
  d.squared_norms_.resize(d.rows_);
  for (std::size_t i = 0; i < d.rows_; ++i)
    d.squared_norms_[i] = quantizedSquaredNorm(d.int8_.data() + i * static_cast<std::size_t>(dimension), d.scales_[i], dimension);
  return d;
}

float CompactDescriptors::squaredDistance(std::size_t i, const CompactDescriptors& other, std::size_t j) const {
  const auto dim = static_cast<std::size_t>(dimension_);
  if (storage_ == DescriptorStorage::kInt8 && other.storage_ == DescriptorStorage::kInt8) {
    // |a - b|^2 = |a|^2 + |b|^2 - 2 sa sb (qa . qb), the dot product exact in int32.
    const float dot = scales_[i] * other.scales_[j] *
                      static_cast<float>(dotInt8(int8_.data() + i * dim, other.int8_.data() + j * dim, dimension_));
    return std::max(0.0f, squared_norms_[i] + other.squared_norms_[j] - 2.0f * dot);
  }
  if (storage_ == DescriptorStorage::kFloat && other.storage_ == DescriptorStorage::kFloat) {
    const float* a = floats_.data() + i * dim;
    const float* b = other.floats_.data() + j * dim;
    float sum = 0.0f;
    for (std::size_t k = 0; k < dim; ++k) {
      const float d = a[k] - b[k];
      sum += d * d;
    }
    return sum;
  }
  // Mixed (a float query against int8 keyframes, say): dequantise the int8 side.
  const CompactDescriptors& f = storage_ == DescriptorStorage::kFloat ? *this : other;
  const CompactDescriptors& q = storage_ == DescriptorStorage::kFloat ? other : *this;
  const std::size_t fi = storage_ == DescriptorStorage::kFloat ? i : j;
  const std::size_t qi = storage_ == DescriptorStorage::kFloat ? j : i;
  const float* a = f.floats_.data() + fi * dim;
  const std::int8_t* b = q.int8_.data() + qi * dim;
  const float s = q.scales_[qi];
  float sum = 0.0f;
  for (std::size_t k = 0; k < dim; ++k) {
    const float d = a[k] - s * static_cast<float>(b[k]);
    sum += d * d;
  }
  return sum;
}

void CompactDescriptors::row(std::size_t i, float* out) const {
  const auto dim = static_cast<std::size_t>(dimension_);
  if (storage_ == DescriptorStorage::kFloat) {
    std::copy_n(floats_.data() + i * dim, dim, out);
    return;
  }
  const std::int8_t* q = int8_.data() + i * dim;
  for (std::size_t k = 0; k < dim; ++k) out[k] = scales_[i] * static_cast<float>(q[k]);
}

void CompactDescriptors::toFloat(DescriptorMatrix& out) const {
  out.resize(static_cast<Eigen::Index>(rows_), dimension_);
  for (std::size_t i = 0; i < rows_; ++i) row(i, out.data() + i * static_cast<std::size_t>(dimension_));
}

DescriptorMatrix CompactDescriptors::toFloat() const {
  DescriptorMatrix out;
  toFloat(out);
  return out;
}

std::size_t CompactDescriptors::memoryBytes() const {
  return floats_.capacity() * sizeof(float) + int8_.capacity() + scales_.capacity() * sizeof(float) +
         squared_norms_.capacity() * sizeof(float);
}

}  // namespace supervins::loop

#include "supervins/nn/tensor.h"

#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace supervins::nn {

void Tensor::AlignedFree::operator()(float* p) const {
  std::free(p);
}

void Tensor::reserve(std::size_t elements) {
  if (elements <= capacity_) return;
  const std::size_t bytes = ((elements * sizeof(float) + 63) / 64) * 64;
  auto* p = static_cast<float*>(std::aligned_alloc(64, bytes));
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, bytes);
  if (size_ > 0) std::memcpy(p, data_.get(), size_ * sizeof(float));
  data_.reset(p);
  capacity_ = bytes / sizeof(float);
  ++allocations_;
}

void Tensor::resize(std::initializer_list<std::int64_t> shape) {
  resize(std::span<const std::int64_t>(shape.begin(), shape.size()));
}

void Tensor::resize(std::span<const std::int64_t> shape) {
  if (shape.size() > static_cast<std::size_t>(kMaxRank)) throw std::invalid_argument("Tensor: rank above 4");
  std::size_t n = 1;
  for (const auto d : shape) {
    if (d < 0) throw std::invalid_argument("Tensor: negative dimension");
    n *= static_cast<std::size_t>(d);
  }
  reserve(n);
  rank_ = static_cast<int>(shape.size());
  shape_.fill(0);
  for (std::size_t i = 0; i < shape.size(); ++i) shape_[i] = shape[i];
  size_ = n;
}

void Tensor::setZero() {
  if (size_ > 0) std::memset(data_.get(), 0, size_ * sizeof(float));
}

std::string Tensor::shapeString() const {
  return shapeToString(shape());
}

std::string shapeToString(std::span<const std::int64_t> shape) {
  return fmt::format("[{}]", fmt::join(shape, ", "));
}

}  // namespace supervins::nn

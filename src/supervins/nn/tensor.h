#pragma once
// A dense float tensor whose storage is kept across resizes: a network sizes its buffers on the
// first frame and then reuses them, because touching fresh memory pages costs ~13 us a page on
// the target machines. Storage is 64-byte aligned (AVX-512 and oneDNN like it) and zeroed when it
// grows, so padded rows never hold NaN or denormals.

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>

namespace supervins::nn {

class Tensor {
 public:
  static constexpr int kMaxRank = 4;

  Tensor() = default;
  explicit Tensor(std::initializer_list<std::int64_t> shape) { resize(shape); }

  /// Sets the shape; reallocates only when the element count exceeds the capacity.
  void resize(std::initializer_list<std::int64_t> shape);
  void resize(std::span<const std::int64_t> shape);
  /// Reserves at least `elements` floats (zeroed), keeping the current shape.
  void reserve(std::size_t elements);

  int rank() const { return rank_; }
  std::int64_t dim(int i) const { return shape_[static_cast<std::size_t>(i)]; }
  std::span<const std::int64_t> shape() const { return {shape_.data(), static_cast<std::size_t>(rank_)}; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  /// How many times storage was (re)allocated: steady-state code keeps this constant.
  std::size_t allocations() const { return allocations_; }

  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  std::span<float> span() { return {data_.get(), size_}; }
  std::span<const float> span() const { return {data_.get(), size_}; }
  float& operator[](std::size_t i) { return data_[i]; }
  float operator[](std::size_t i) const { return data_[i]; }

  void setZero();
  std::string shapeString() const;

 private:
  struct AlignedFree {
    void operator()(float* p) const;
  };
  std::unique_ptr<float[], AlignedFree> data_;
  std::array<std::int64_t, kMaxRank> shape_{};
  int rank_ = 0;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  std::size_t allocations_ = 0;
};

/// "[a, b, c]" for messages.
std::string shapeToString(std::span<const std::int64_t> shape);

}  // namespace supervins::nn

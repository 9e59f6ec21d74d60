#pragma once
// Matrix products on oneDNN's matmul primitive, for the transformer (LightGlue). A primitive is
// specialised to its shapes and strides, and creating one costs about a millisecond, so every
// shape seen is cached together with its memory objects; a call only swaps data pointers and
// executes, with no allocation. Callers keep the number of distinct shapes small by rounding
// point counts up (LightGlue pads them to a multiple of 64).

#include <cstdint>
#include <memory>
#include <unordered_map>

#include <oneapi/dnnl/dnnl.hpp>

namespace supervins::nn {

class Matmul {
 public:
  Matmul();
  ~Matmul();
  Matmul(const Matmul&) = delete;
  Matmul& operator=(const Matmul&) = delete;

  /// C[M x N] = alpha * op(A) * op(B) (+ bias[N]), all float, row-major with leading dimensions.
  /// op(A) = A stored [M x K] (or [K x M] when `a_transposed`); op(B) = B stored [K x N] (or
  /// [N x K], a torch Linear weight, when `b_transposed`).
  void run(std::int64_t m, std::int64_t n, std::int64_t k, const float* a, std::int64_t lda, bool a_transposed,
           const float* b, std::int64_t ldb, bool b_transposed, float* c, std::int64_t ldc, const float* bias = nullptr,
           float alpha = 1.f);

  std::size_t cachedPrimitives() const { return cache_.size(); }

 private:
  struct Key {
    std::int64_t m, n, k, lda, ldb, ldc;
    bool a_t, b_t, bias;
    float alpha;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };
  struct Entry {
    dnnl::matmul primitive;
    dnnl::memory a, b, c, bias;
    std::unordered_map<int, dnnl::memory> args;
  };

  dnnl::engine engine_;
  dnnl::stream stream_;
  std::unordered_map<Key, std::unique_ptr<Entry>, KeyHash> cache_;
};

}  // namespace supervins::nn

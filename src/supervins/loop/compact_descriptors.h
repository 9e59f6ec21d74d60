#pragma once
// The descriptors a loop keyframe keeps for as long as the run lasts, stored compactly.
//
// Why: a keyframe holds up to 600 descriptors of the loop extractor (the shipped SuperPoint's
// are 128 floats: 307 KB); the pose graph keeps ~2 keyframes per second of flight, so over a
// 30-minute run float descriptors alone would be ~1.2 GB. As int8 with one float scale per
// descriptor (quantized_descriptor.h, the vocabulary's own quantisation) they take a quarter of
// that, and the words a descriptor falls into do not change (the vocabulary quantises its input
// the same way). Float storage stays
// selectable (`--loop-descriptors float`), the reference the int8 recall is measured against
// (docs/benchmarks.md, "Bounded memory over long runs").

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "supervins/loop/descriptor_kind.h"

namespace supervins::loop {

enum class DescriptorStorage : std::uint8_t {
  kFloat = 0,  ///< 4 bytes per value: exact
  kInt8 = 1,   ///< 1 byte per value + 4 per descriptor: x ~= scale * q, error <= 0.4 % of max |x|
};

/// "float" or "int8" (the spelling of `--loop-descriptors`).
std::string toString(DescriptorStorage storage);

class CompactDescriptors {
 public:
  CompactDescriptors() = default;
  /// Stores `descriptors` (one per row) in the given form.
  static CompactDescriptors fromFloat(const DescriptorMatrix& descriptors, DescriptorStorage storage);
  /// Takes int8 values (rows x dimension, row-major) and their scales as stored in a map file.
  static CompactDescriptors fromInt8(std::vector<std::int8_t> values, std::vector<float> scales, int dimension);

  DescriptorStorage storage() const { return storage_; }
  std::size_t rows() const { return rows_; }
  int dimension() const { return dimension_; }
  bool empty() const { return rows_ == 0; }

  /// Squared Euclidean distance between row i of this set and row j of `other` (same dimension;
  /// either storage: int8 against int8 is an exact integer dot product).
  float squaredDistance(std::size_t i, const CompactDescriptors& other, std::size_t j) const;
  /// Row i as floats (dequantised for int8).
  void row(std::size_t i, float* out) const;
  /// All rows as floats (dequantised for int8), resizing `out`.
  void toFloat(DescriptorMatrix& out) const;
  DescriptorMatrix toFloat() const;

  /// Raw storage (map files).
  const std::vector<float>& floatValues() const { return floats_; }
  const std::vector<std::int8_t>& int8Values() const { return int8_; }
  const std::vector<float>& scales() const { return scales_; }

  /// Bytes of heap held.
  std::size_t memoryBytes() const;

 private:
  DescriptorStorage storage_ = DescriptorStorage::kInt8;
  std::size_t rows_ = 0;
  int dimension_ = 0;
  std::vector<float> floats_;          ///< kFloat: rows x dimension
  std::vector<std::int8_t> int8_;      ///< kInt8: rows x dimension
  std::vector<float> scales_;          ///< kInt8: one per row
  std::vector<float> squared_norms_;   ///< one per row (both storages)
};

}  // namespace supervins::loop

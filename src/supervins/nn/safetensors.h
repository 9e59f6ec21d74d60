#pragma once
// Reading and writing safetensors files (https://github.com/huggingface/safetensors), the weight
// format of the engine: 8-byte little-endian header length, a JSON header naming each tensor's
// dtype, shape and byte range, then the raw data. Every problem (missing tensor, wrong shape,
// wrong dtype, truncated file, malformed header) is an InputError naming the file and tensor.

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace supervins::nn {

enum class DType { kF32, kF16, kBF16, kF64, kI64, kI32, kI8, kU8, kBool };

/// Bytes per element and the safetensors spelling ("F32", ...).
std::size_t dtypeSize(DType dtype);
std::string dtypeName(DType dtype);

class SafetensorsFile {
 public:
  struct Entry {
    DType dtype = DType::kF32;
    std::vector<std::int64_t> shape;
    std::size_t begin = 0;  ///< byte offset in the data section
    std::size_t end = 0;
  };

  /// Reads and validates the whole file (weights are a few MB).
  static SafetensorsFile open(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  bool has(const std::string& name) const { return entries_.count(name) != 0; }
  std::vector<std::string> names() const;
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  /// The entry of `name`; throws InputError("missing tensor 'name'") when absent.
  const Entry& entry(const std::string& name) const;

  /// The F32 tensor `name`, checked against `expected_shape`.
  std::vector<float> floats(const std::string& name, std::span<const std::int64_t> expected_shape) const;
  std::vector<float> floats(const std::string& name, std::initializer_list<std::int64_t> expected_shape) const {
    return floats(name, std::span<const std::int64_t>(expected_shape.begin(), expected_shape.size()));
  }
  /// The F32 tensor `name` of any shape.
  std::vector<float> floats(const std::string& name) const;
  /// An I64 (or I32) tensor of any shape, widened to int64.
  std::vector<std::int64_t> integers(const std::string& name) const;

 private:
  std::filesystem::path path_;
  std::vector<unsigned char> data_;  ///< the data section
  std::map<std::string, Entry> entries_;
  std::map<std::string, std::string> metadata_;
};

/// One tensor to write: F32 or I64 data with its shape.
struct TensorToWrite {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> f32;         ///< used when i64 is empty
  std::vector<std::int64_t> i64;  ///< set for integer tensors
  bool integer = false;           ///< I64 even when empty
};

/// Writes a safetensors file atomically (names sorted, 8-byte aligned header).
void writeSafetensors(const std::filesystem::path& path, const std::vector<TensorToWrite>& tensors,
                      const std::map<std::string, std::string>& metadata = {});

}  // namespace supervins::nn

#include "supervins/nn/safetensors.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "supervins/nn/tensor.h"

namespace supervins::nn {

namespace {

struct DTypeInfo {
  const char* name;
  DType dtype;
  std::size_t size;
};
constexpr DTypeInfo kDTypes[] = {
    {"F32", DType::kF32, 4}, {"F16", DType::kF16, 2}, {"BF16", DType::kBF16, 2},
    {"F64", DType::kF64, 8}, {"I64", DType::kI64, 8}, {"I32", DType::kI32, 4},
    {"I8", DType::kI8, 1},   {"U8", DType::kU8, 1},   {"BOOL", DType::kBool, 1},
};

std::size_t elementCount(const std::vector<std::int64_t>& shape) {
  std::size_t n = 1;
  for (const auto d : shape) n *= static_cast<std::size_t>(d);
  return n;
}

}  // namespace

std::size_t dtypeSize(DType dtype) {
  for (const auto& d : kDTypes)
    if (d.dtype == dtype) return d.size;
  return 0;
}

std::string dtypeName(DType dtype) {
  for (const auto& d : kDTypes)
    if (d.dtype == dtype) return d.name;
  return "?";
}

SafetensorsFile SafetensorsFile::open(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(file, 0, "cannot open the weights file");
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  if (file_size < 8) throw InputError(file, 0, "truncated safetensors file: shorter than its 8-byte header length");
  unsigned char length_bytes[8];
  in.read(reinterpret_cast<char*>(length_bytes), 8);
  std::uint64_t header_length = 0;
  for (int i = 7; i >= 0; --i) header_length = (header_length << 8) | length_bytes[i];
  if (header_length > file_size - 8) {
    throw InputError(file, 0,
                     fmt::format("truncated or not a safetensors file: header of {} bytes announced, file has {} bytes",
                                 header_length, file_size));
  }
  std::string header(static_cast<std::size_t>(header_length), '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_length));

  SafetensorsFile result;
  result.path_ = path;
  result.data_.resize(file_size - 8 - header_length);
  in.read(reinterpret_cast<char*>(result.data_.data()), static_cast<std::streamsize>(result.data_.size()));
  if (!in) throw InputError(file, 0, "read error");

  nlohmann::json json;
  try {
    json = nlohmann::json::parse(header);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, fmt::format("malformed safetensors header: {}", e.what()));
  }
  if (!json.is_object()) throw InputError(file, 0, "malformed safetensors header: not a JSON object");
  for (const auto& item : json.items()) {
    // Named copies, not a structured binding: a lambda below captures the name, which C++20
    // allows only from clang 16 (the fuzz build uses clang 14).
    const std::string& name = item.key();
    const auto& value = item.value();
    if (name == "__metadata__") {
      if (value.is_object())
        for (const auto& [k, v] : value.items()) result.metadata_[k] = v.is_string() ? v.get<std::string>() : v.dump();
      continue;
    }
    const auto bad = [&](const std::string& what) {
      return InputError(file, 0, fmt::format("tensor '{}': {}", name, what));
    };
    if (!value.is_object() || !value.contains("dtype") || !value.contains("shape") || !value.contains("data_offsets"))
      throw bad("header entry lacks dtype, shape or data_offsets");
    Entry entry;
    const auto dtype = value["dtype"].is_string() ? value["dtype"].get<std::string>() : std::string("?");
    const auto* info =
        std::find_if(std::begin(kDTypes), std::end(kDTypes), [&](const DTypeInfo& d) { return dtype == d.name; });
    if (info == std::end(kDTypes)) throw bad(fmt::format("unknown dtype '{}'", dtype));
    entry.dtype = info->dtype;
    if (!value["shape"].is_array()) throw bad("shape is not a list");
    for (const auto& d : value["shape"]) {
      if (!d.is_number_integer() || d.get<std::int64_t>() < 0) throw bad("shape holds a non-integer or negative size");
      entry.shape.push_back(d.get<std::int64_t>());
    }
    const auto& offsets = value["data_offsets"];
    if (!offsets.is_array() || offsets.size() != 2 || !offsets[0].is_number_unsigned() ||
        !offsets[1].is_number_unsigned())
      throw bad("data_offsets is not [begin, end]");
    entry.begin = offsets[0].get<std::size_t>();
    entry.end = offsets[1].get<std::size_t>();
    if (entry.end < entry.begin) throw bad("data_offsets end before begin");
    if (entry.end > result.data_.size()) {
      throw bad(fmt::format("truncated file: the tensor ends at data byte {} but the file holds {} data bytes",
                            entry.end, result.data_.size()));
    }
    if (entry.end - entry.begin != elementCount(entry.shape) * info->size) {
      throw bad(fmt::format("{} bytes for shape {} of {}", entry.end - entry.begin, shapeToString(entry.shape), dtype));
    }
    result.entries_.emplace(name, std::move(entry));
  }
  return result;
}

std::vector<std::string> SafetensorsFile::names() const {
  std::vector<std::string> out;
  for (const auto& [name, entry] : entries_) out.push_back(name);
  return out;
}

const SafetensorsFile::Entry& SafetensorsFile::entry(const std::string& name) const {
  const auto it = entries_.find(name);
  if (it == entries_.end()) throw InputError(path_.string(), 0, fmt::format("missing tensor '{}'", name));
  return it->second;
}

std::vector<float> SafetensorsFile::floats(const std::string& name) const {
  const Entry& e = entry(name);
  if (e.dtype != DType::kF32) {
    throw InputError(
        path_.string(), 0,
        fmt::format("tensor '{}': dtype {}, expected F32 (convert the weights to float32)", name, dtypeName(e.dtype)));
  }
  std::vector<float> out(elementCount(e.shape));
  if (!out.empty()) std::memcpy(out.data(), data_.data() + e.begin, out.size() * sizeof(float));
  return out;
}

std::vector<float> SafetensorsFile::floats(const std::string& name, std::span<const std::int64_t> expected) const {
  const Entry& e = entry(name);
  if (!std::equal(e.shape.begin(), e.shape.end(), expected.begin(), expected.end())) {
    throw InputError(
        path_.string(), 0,
        fmt::format("tensor '{}': shape {}, expected {}", name, shapeToString(e.shape), shapeToString(expected)));
  }
  return floats(name);
}

std::vector<std::int64_t> SafetensorsFile::integers(const std::string& name) const {
  const Entry& e = entry(name);
  const std::size_t n = elementCount(e.shape);
  std::vector<std::int64_t> out(n);
  if (e.dtype == DType::kI64) {
    if (n > 0) std::memcpy(out.data(), data_.data() + e.begin, n * sizeof(std::int64_t));
  } else if (e.dtype == DType::kI32) {
    for (std::size_t i = 0; i < n; ++i) {
      std::int32_t v = 0;
      std::memcpy(&v, data_.data() + e.begin + i * 4, 4);
      out[i] = v;
    }
  } else {
    throw InputError(path_.string(), 0, fmt::format("tensor '{}': dtype {}, expected I64", name, dtypeName(e.dtype)));
  }
  return out;
}

void writeSafetensors(const std::filesystem::path& path, const std::vector<TensorToWrite>& tensors,
                      const std::map<std::string, std::string>& metadata) {
  std::vector<const TensorToWrite*> sorted;
  for (const auto& t : tensors) sorted.push_back(&t);
  std::sort(sorted.begin(), sorted.end(), [](const auto* a, const auto* b) { return a->name < b->name; });
  nlohmann::json header = nlohmann::json::object();
  std::size_t offset = 0;
  for (const auto* t : sorted) {
    const bool integer = t->integer || !t->i64.empty();
    const std::size_t count = integer ? t->i64.size() : t->f32.size();
    if (count != elementCount(t->shape))
      throw std::invalid_argument(fmt::format("writeSafetensors: tensor '{}' has {} values for shape {}", t->name,
                                              count, shapeToString(t->shape)));
    const std::size_t bytes = count * (integer ? 8 : 4);
    header[t->name] = {
        {"dtype", integer ? "I64" : "F32"}, {"shape", t->shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  writeFileAtomically(path, [&](std::ostream& out) {
    const std::uint64_t length = text.size();
    unsigned char bytes[8];
    for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>((length >> (8 * i)) & 0xFF);
    out.write(reinterpret_cast<const char*>(bytes), 8);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    for (const auto* t : sorted) {
      if (t->integer || !t->i64.empty())
        out.write(reinterpret_cast<const char*>(t->i64.data()), static_cast<std::streamsize>(t->i64.size() * 8));
      else if (!t->f32.empty())
        out.write(reinterpret_cast<const char*>(t->f32.data()), static_cast<std::streamsize>(t->f32.size() * 4));
    }
  });
}

}  // namespace supervins::nn

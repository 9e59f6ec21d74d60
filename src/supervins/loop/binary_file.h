#pragma once
// Versioned binary files (vocabularies, maps): fields are written in native little-endian
// order with a CRC-32 over everything after the magic, so that a truncated or garbled file is
// refused with a message that says which, instead of loading a wrong model.
//
// The reader knows the file size up front, so every read checks that the bytes are there and
// a short file names the field that is cut off.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>

namespace supervins::loop {

static_assert(std::endian::native == std::endian::little, "the binary formats are little-endian");

class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}

  /// Raw bytes that are not covered by the checksum (the magic).
  void writeMagic(std::string_view magic);

  template <typename T>
  void write(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    writeBytes(&value, sizeof(T));
  }
  template <typename T>
  void writeArray(const T* data, std::size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    writeBytes(data, sizeof(T) * count);
  }
  /// uint32 length + bytes.
  void writeString(std::string_view text);
  /// Appends the CRC-32 of everything written since the magic.
  void writeChecksum();
  /// The CRC-32 of everything written since the magic, so far.
  std::uint32_t checksum() const { return crc_; }

 private:
  void writeBytes(const void* data, std::size_t bytes);

  std::ostream& out_;
  std::uint32_t crc_ = 0;
};

class BinaryReader {
 public:
  /// Opens `path`; `what` ("vocabulary", "map") is used in messages. Throws InputError.
  BinaryReader(const std::filesystem::path& path, std::string what);

  std::uint64_t size() const { return size_; }
  std::uint64_t offset() const { return offset_; }
  const std::string& path() const { return path_; }

  /// Reads `magic.size()` raw bytes and checks them; false when they differ (the file is
  /// something else, e.g. the text format).
  bool readMagic(std::string_view magic);

  template <typename T>
  T read(std::string_view field) {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    readBytes(&value, sizeof(T), field);
    return value;
  }
  template <typename T>
  void readArray(T* data, std::size_t count, std::string_view field) {
    static_assert(std::is_trivially_copyable_v<T>);
    readBytes(data, sizeof(T) * count, field);
  }
  /// A string written by writeString, at most `max_length` bytes.
  std::string readString(std::string_view field, std::size_t max_length);

  /// Throws "truncated" unless `bytes` more bytes (plus the checksum) are in the file; call it
  /// before allocating arrays whose sizes come from the header, so that a garbled count cannot
  /// make the loader allocate gigabytes.
  void requireRemaining(std::uint64_t bytes, std::string_view what);
  /// Reads the stored CRC-32, compares it with the bytes read so far and checks that the file
  /// ends there. Returns the CRC.
  std::uint32_t verifyChecksumAndEnd();

  [[noreturn]] void fail(const std::string& what) const;

 private:
  void readBytes(void* data, std::size_t bytes, std::string_view field);

  std::string path_;
  std::string what_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
  std::uint64_t offset_ = 0;
  std::uint32_t crc_ = 0;
};

}  // namespace supervins::loop

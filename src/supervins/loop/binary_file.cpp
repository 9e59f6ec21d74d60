#include "supervins/loop/binary_file.h"

#include <algorithm>
#include <system_error>

#include <fmt/format.h>
#include <zlib.h>

#include "supervins/common/error.h"

namespace supervins::loop {

namespace {

// zlib's crc32 takes at most UINT_MAX bytes per call.
std::uint32_t updateCrc(std::uint32_t crc, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const Bytef*>(data);
  while (bytes > 0) {
    const std::size_t chunk = std::min<std::size_t>(bytes, 1u << 30);
    crc = static_cast<std::uint32_t>(crc32_z(crc, p, chunk));
    p += chunk;
    bytes -= chunk;
  }
  return crc;
}

}  // namespace

void BinaryWriter::writeMagic(std::string_view magic) {
  out_.write(magic.data(), static_cast<std::streamsize>(magic.size()));
}

void BinaryWriter::writeBytes(const void* data, std::size_t bytes) {
  crc_ = updateCrc(crc_, data, bytes);
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}

void BinaryWriter::writeString(std::string_view text) {
  write(static_cast<std::uint32_t>(text.size()));
  writeBytes(text.data(), text.size());
}

void BinaryWriter::writeChecksum() {
  const std::uint32_t crc = crc_;
  out_.write(reinterpret_cast<const char*>(&crc), sizeof(crc));
}

BinaryReader::BinaryReader(const std::filesystem::path& path, std::string what)
    : path_(path.string()), what_(std::move(what)) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path_, 0, fmt::format("no such {} file", what_));
  size_ = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path_, 0, fmt::format("cannot read the {} file: {}", what_, ec.message()));
  in_.open(path, std::ios::binary);
  if (!in_) throw InputError(path_, 0, fmt::format("cannot open the {} file", what_));
}

void BinaryReader::fail(const std::string& what) const {
  throw InputError(path_, 0, what);
}

bool BinaryReader::readMagic(std::string_view magic) {
  if (size_ < magic.size()) return false;
  std::string bytes(magic.size(), '\0');
  in_.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!in_) fail(fmt::format("cannot read the {} file", what_));
  offset_ += magic.size();
  return bytes == magic;
}

void BinaryReader::readBytes(void* data, std::size_t bytes, std::string_view field) {
  if (offset_ + bytes > size_) {
    fail(fmt::format("truncated {} file: {} needs {} bytes at offset {}, but the file has {} bytes", what_, field,
                     bytes, offset_, size_));
  }
  in_.read(static_cast<char*>(data), static_cast<std::streamsize>(bytes));
  if (!in_) fail(fmt::format("read error in the {} file at offset {} ({})", what_, offset_, field));
  crc_ = updateCrc(crc_, data, bytes);
  offset_ += bytes;
}

std::string BinaryReader::readString(std::string_view field, std::size_t max_length) {
  const auto length = read<std::uint32_t>(field);
  if (length > max_length) {
    fail(fmt::format("garbled {} file: {} is {} bytes long (at most {} expected)", what_, field, length, max_length));
  }
  std::string text(length, '\0');
  readBytes(text.data(), length, field);
  return text;
}

void BinaryReader::requireRemaining(std::uint64_t bytes, std::string_view what) {
  const std::uint64_t needed = bytes + sizeof(std::uint32_t);
  if (offset_ + needed > size_) {
    fail(fmt::format("truncated {} file: the header announces {} ({} bytes from offset {}), but the file has {} bytes",
                     what_, what, needed, offset_, size_));
  }
}

std::uint32_t BinaryReader::verifyChecksumAndEnd() {
  const std::uint32_t computed = crc_;
  const auto stored = read<std::uint32_t>("checksum");
  if (stored != computed) {
    fail(
        fmt::format("corrupted {} file: checksum {:08x} does not match the content ({:08x})", what_, stored, computed));
  }
  if (offset_ != size_) {
    fail(fmt::format("garbled {} file: {} unexpected bytes after the end of the content", what_, size_ - offset_));
  }
  return computed;
}

}  // namespace supervins::loop

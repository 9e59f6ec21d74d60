#pragma once
// A file's SHA-256, so that a report can say which weights ran: two files with the same name but
// different contents (retrained weights) are told apart, and the value can be checked with
// `sha256sum`.

#include <cstdint>
#include <filesystem>
#include <string>

namespace supervins {

struct FileFingerprint {
  std::string sha256;  ///< 64 lowercase hex digits
  std::uintmax_t bytes = 0;
};

/// Throws InputError naming the file when it cannot be read.
FileFingerprint fingerprintFile(const std::filesystem::path& path);

}  // namespace supervins

#pragma once
// What every fuzz target shares: the input written to a file (the parsers read files, as the
// commands do), in a private folder per process under /dev/shm when it exists (a write per
// execution costs a few microseconds there).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace supervins::fuzz {

inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
    auto d = base / ("supervins_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes `size` bytes to scratchDir() / name and returns the path.
inline std::filesystem::path writeInput(const std::uint8_t* data, std::size_t size, const std::string& name) {
  const std::filesystem::path path = scratchDir() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

inline void writeText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::trunc) << text;
}

}  // namespace supervins::fuzz

// The contract under test: bad input gives a C++ exception with a message (InputError,
// ConfigError, ...), never a crash, a sanitizer report, a hang or another kind of exception.
#define SUPERVINS_FUZZ_EXPECTED_ERRORS(body) \
  try {                                      \
    body;                                    \
  } catch (const std::exception&) {          \
  }                                          \
  return 0

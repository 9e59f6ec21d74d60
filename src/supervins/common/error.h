#pragma once
// Errors for bad input. Every message names where the problem is (file and line, or file and
// key) so that a user can fix the input; the `supervins` command turns them into one line on
// stderr and a non-zero exit.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace supervins {

/// Malformed, missing or inconsistent input data (dataset files, trajectories, images).
class InputError : public std::runtime_error {
 public:
  /// `line` is 1-based; 0 means the problem concerns the whole file.
  InputError(const std::string& file, std::size_t line, const std::string& what);
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A configuration value that is missing, of the wrong type or out of range.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& key, const std::string& what);
};

}  // namespace supervins

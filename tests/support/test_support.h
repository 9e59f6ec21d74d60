#pragma once
// Shared helpers for the GoogleTest suite: where the third-party data lives, scratch folders,
// and a way to run the `supervins` binary.

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace supervins::test {

/// ../shared (or $SUPERVINS_SHARED) when it exists.
std::optional<std::filesystem::path> sharedDir();
/// A file or folder under ../shared/<relative>, when present.
std::optional<std::filesystem::path> sharedPath(const std::string& relative);

std::filesystem::path sourceDir();
std::filesystem::path binaryDir();
/// The built `supervins` command.
std::filesystem::path supervinsBinary();

/// A fresh, empty folder for this test (removed at the start of the next run).
std::filesystem::path scratchDir(const std::string& name);

void writeText(const std::filesystem::path& path, const std::string& text);
std::string readText(const std::filesystem::path& path);

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};
/// Runs a shell command line, capturing its output.
CommandResult runCommand(const std::string& command_line);

}  // namespace supervins::test

/// Skips the current test with a message when ../shared/<relative> is absent; otherwise
/// defines `variable` as its path.
#define SUPERVINS_REQUIRE_SHARED(variable, relative)                                    \
  const auto variable##_optional = ::supervins::test::sharedPath(relative);             \
  if (!variable##_optional) GTEST_SKIP() << "../shared/" << (relative) << " is absent"; \
  const std::filesystem::path variable = *variable##_optional

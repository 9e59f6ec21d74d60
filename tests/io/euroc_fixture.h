#pragma once
// A tiny, valid EuRoC/ASL folder written by the tests, which then break one piece at a time.

#include <filesystem>

namespace supervins::test {

struct TinyEurocOptions {
  int frames = 4;
  int imu_samples = 40;
  bool stereo = true;
  int width = 16;
  int height = 12;
};

/// Writes <dir>/mav0/... and returns <dir>.
std::filesystem::path writeTinyEuroc(const std::filesystem::path& dir, const TinyEurocOptions& options = {});

}  // namespace supervins::test

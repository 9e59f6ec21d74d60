#pragma once
// Helpers of the nn tests: generating PyTorch reference cases with Debian's interpreter, and
// comparing arrays by their maximum relative error.

#include <filesystem>
#include <optional>
#include <span>
#include <string>

namespace supervins::nn::test {

/// Debian's interpreter with torch, or nullopt (the caller skips with the returned message).
std::optional<std::string> missingTorchReason();

/// Runs tests/nn/reference/make_cases.py `arguments` into `outdir`; fails the test on error.
void makeCase(const std::string& model, const std::filesystem::path& outdir, const std::string& arguments);

/// max_i |a_i - b_i| / max(|b_i|, floor): the relative error, with `floor` guarding values near 0.
double maxRelativeError(std::span<const float> actual, std::span<const float> expected, double floor);

}  // namespace supervins::nn::test

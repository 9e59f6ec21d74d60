#include "nn_test_support.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace supervins::nn::test {

std::optional<std::string> missingTorchReason() {
  // Checked once per test process: importing torch takes seconds.
  static const bool available =
      supervins::test::runCommand("/usr/bin/python3 -c 'import torch, numpy, cv2'").exit_code == 0;
  if (!available) return "Debian's python3-torch / numpy / opencv are not installed (scripts/install_deps.sh)";
  return std::nullopt;
}

void makeCase(const std::string& model, const std::filesystem::path& outdir, const std::string& arguments) {
  const auto script = supervins::test::sourceDir() / "tests" / "nn" / "reference" / "make_cases.py";
  const auto r = supervins::test::runCommand("/usr/bin/python3 " + script.string() + " " + model + " " +
                                             outdir.string() + " " + arguments);
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

double maxRelativeError(std::span<const float> actual, std::span<const float> expected, double floor) {
  EXPECT_EQ(actual.size(), expected.size());
  double worst = 0;
  for (std::size_t i = 0; i < std::min(actual.size(), expected.size()); ++i) {
    const double denom = std::max(std::abs(static_cast<double>(expected[i])), floor);
    worst = std::max(worst, std::abs(static_cast<double>(actual[i]) - expected[i]) / denom);
  }
  return worst;
}

}  // namespace supervins::nn::test

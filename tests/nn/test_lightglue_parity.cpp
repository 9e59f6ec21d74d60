// LightGlue in C++ against the PyTorch reference (training/supervins_models/lightglue.py) with
// random weights saved in the released superpoint_lightglue.pth layout (old `self_attn.{i}`
// names) and converted by training/convert_official.py. Tolerances are the 1e-4:
// - the log-assignment is compared in log space with an absolute floor of 1 (values with
//   |v| < 1 are held to 1e-4 absolute, i.e. 1e-4 relative in probability);
// - match scores are probabilities above the 0.1 filter threshold, compared relatively;
// - matches, the stopping layer and the pruned index sets must be identical.

#include <algorithm>
#include <cstdio>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "nn_test_support.h"
#include "supervins/nn/lightglue.h"
#include "supervins/nn/safetensors.h"
#include "support/test_support.h"

namespace supervins::nn {
namespace {

std::vector<Eigen::Vector2f> points(const std::vector<float>& xy) {
  std::vector<Eigen::Vector2f> out;
  for (std::size_t i = 0; i + 1 < xy.size(); i += 2) out.emplace_back(xy[i], xy[i + 1]);
  return out;
}

void expectParity(const std::filesystem::path& dir, const LightGlueConfig& config, std::size_t min_matches) {
  const auto in = SafetensorsFile::open(dir / "inputs.safetensors");
  const auto expected = SafetensorsFile::open(dir / "expected.safetensors");
  LightGlue net(dir / "weights.safetensors", config);
  const auto k0 = points(in.floats("kpts0")), k1 = points(in.floats("kpts1"));
  const auto d0 = in.floats("desc0"), d1 = in.floats("desc1");
  const auto s0 = in.floats("size0"), s1 = in.floats("size1");
  MatchResult result;
  net.match(k0, d0.data(), {static_cast<int>(s0[0]), static_cast<int>(s0[1])}, k1, d1.data(),
            {static_cast<int>(s1[0]), static_cast<int>(s1[1])}, result);

  EXPECT_EQ(result.stop_layer, expected.integers("stop_layer").at(0));
  const auto kept0 = expected.integers("kept0"), kept1 = expected.integers("kept1");
  ASSERT_EQ(std::vector<std::int64_t>(net.keptIndices(0).begin(), net.keptIndices(0).end()), kept0);
  ASSERT_EQ(std::vector<std::int64_t>(net.keptIndices(1).begin(), net.keptIndices(1).end()), kept1);

  const auto la = expected.floats("log_assignment");
  ASSERT_EQ(net.logAssignment().size(), la.size());
  const double la_error = test::maxRelativeError(net.logAssignment(), la, 1.0);
  EXPECT_LE(la_error, 1e-4);

  const auto m = expected.integers("matches");
  const auto sc = expected.floats("scores");
  ASSERT_GE(sc.size(), min_matches) << "the case should produce matches";
  std::vector<std::pair<int, int>> expected_pairs, actual_pairs;
  for (std::size_t i = 0; i < sc.size(); ++i)
    expected_pairs.emplace_back(static_cast<int>(m[2 * i]), static_cast<int>(m[2 * i + 1]));
  std::vector<float> scores;
  for (const auto& match : result.matches) {
    actual_pairs.emplace_back(match.index0, match.index1);
    scores.push_back(match.score);
  }
  ASSERT_EQ(actual_pairs, expected_pairs);
  const double score_error = test::maxRelativeError(scores, sc, 1e-3);
  EXPECT_LE(score_error, 1e-4);
  std::printf("%zu matches, stop layer %d, kept %d/%zu and %d/%zu; max error: log-assignment %.2e, scores %.2e\n",
              scores.size(), result.stop_layer, result.kept0, k0.size(), result.kept1, k1.size(), la_error,
              score_error);
}

class LightGlueParity : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto reason = test::missingTorchReason()) GTEST_SKIP() << *reason;
  }
};

TEST_F(LightGlueParity, FullDepthSuperPointSizeMatchesPyTorch) {
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("lightglue", dir, "--layers 3 --points 300,250 --seed 1");
  LightGlueConfig config;  // 256-d, 4 heads as the official SuperPoint LightGlue
  config.n_layers = 3;
  config.depth_confidence = -1;
  config.width_confidence = -1;
  ASSERT_NO_FATAL_FAILURE(expectParity(dir, config, 20));
}

TEST_F(LightGlueParity, TwoComputeThreadsMatchPyTorch) {
  // The same case on two OpenMP threads: oneDNN splits the products differently, the result
  // must stay within the same bounds.
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("lightglue", dir, "--layers 3 --points 300,250 --seed 1");
  LightGlueConfig config;
  config.n_layers = 3;
  config.depth_confidence = -1;
  config.width_confidence = -1;
  config.threads = 2;
  ASSERT_NO_FATAL_FAILURE(expectParity(dir, config, 20));
}

TEST_F(LightGlueParity, LighterGlueShapeWithInputProjectionMatchesPyTorch) {
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("lightglue", dir, "--layers 2 --input-dim 64 --dim 96 --heads 1 --points 200,230 --seed 2");
  const auto config0 = LightGlueConfig::fromWeights(dir / "weights.safetensors");
  EXPECT_EQ(config0.input_dim, 64);
  EXPECT_EQ(config0.descriptor_dim, 96);
  EXPECT_EQ(config0.num_heads, 1);
  EXPECT_EQ(config0.n_layers, 2);
  LightGlueConfig config = config0;
  config.depth_confidence = -1;
  config.width_confidence = -1;
  ASSERT_NO_FATAL_FAILURE(expectParity(dir, config, 10));
}

TEST_F(LightGlueParity, AdaptiveDepthAndWidthMatchPyTorch) {
  const auto dir = supervins::test::scratchDir("case");
  // Token confidences biased so that some tokens are confident: points get pruned and the
  // network exits at layer 3 of 5 (as the generator reports).
  test::makeCase("lightglue", dir,
                 "--layers 5 --depth-confidence 0.6 --width-confidence 0.5 --confidence-bias 1.5 --seed 0");
  LightGlueConfig config;
  config.n_layers = 5;
  config.depth_confidence = 0.6f;
  config.width_confidence = 0.5f;
  ASSERT_NO_FATAL_FAILURE(expectParity(dir, config, 10));
}

}  // namespace
}  // namespace supervins::nn

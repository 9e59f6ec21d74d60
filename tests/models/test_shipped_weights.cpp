// The shipped weights (models/*.safetensors) through the C++ engine, against a golden output.
//
// CI never trains. training/make_golden.py ran the PyTorch reference models (an independent
// implementation, training/supervins_models) with the shipped weights on two fixed synthetic
// frames (tests/models/data/golden_frame{0,1}.png, the second after a small known camera motion)
// and stored their SuperPoint keypoints, scores, leading descriptors and LightGlue matches. Any
// accidental change of the weight files, of the engine or of its defaults shows up here.
//
// Tolerances: the nn parity tests hold the engine to 1e-4 relative error against PyTorch, so
// scores and descriptors are compared at 1e-4 relative (with a floor of 1e-3 for descriptor
// components near zero, which are differences of larger terms). Keypoint positions are integer
// pixels and must be identical, except that the last few of the top-k may swap with candidates of
// nearly the same score: positions are required to match for every golden keypoint whose score
// is clearly (0.1 %) above the weakest kept score, and the count must be the same. Matches: every
// golden match with score >= filter threshold + 0.05 must be found with the same pair and score
// (1e-3 absolute), and every C++ match must be golden or have a score within 0.05 of the threshold.

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "support/test_support.h"
#include "supervins/nn/lightglue.h"
#include "supervins/nn/superpoint.h"

namespace supervins::nn {
namespace {

namespace fs = std::filesystem;

fs::path modelsDir() { return test::sourceDir() / "models"; }
fs::path dataDir() { return test::sourceDir() / "tests" / "models" / "data"; }

nlohmann::json golden() {
  std::ifstream in(dataDir() / "golden_output.json");
  if (!in) throw std::runtime_error("tests/models/data/golden_output.json is missing");
  return nlohmann::json::parse(in);
}

cv::Mat frame(const std::string& name) {
  cv::Mat img = cv::imread((dataDir() / name).string(), cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error("cannot read tests/models/data/" + name);
  return img;
}

SuperPointConfig superPointConfig(const nlohmann::json& g) {
  auto config = SuperPointConfig::fromWeights(modelsDir() / g.at("superpoint_weights").get<std::string>());
  config.max_keypoints = g.at("max_keypoints").get<int>();
  config.keypoint_threshold = g.at("keypoint_threshold").get<float>();
  return config;
}

void expectKeypointsMatchGolden(const Features& f, const nlohmann::json& expected) {
  const auto& kps = expected.at("keypoints");
  const auto& scores = expected.at("scores");
  ASSERT_GT(kps.size(), 50u) << "the golden frame should give plenty of keypoints";
  ASSERT_EQ(f.size(), kps.size());
  const float weakest = scores.back().get<float>();
  std::map<std::pair<int, int>, float> actual;
  for (std::size_t i = 0; i < f.size(); ++i)
    actual[{static_cast<int>(f.keypoints[i].x()), static_cast<int>(f.keypoints[i].y())}] = f.scores[i];
  int checked = 0;
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const float s = scores[i].get<float>();
    if (s < weakest * 1.001f) continue;  // may swap with a candidate of nearly the same score
    const std::pair<int, int> xy{kps[i][0].get<int>(), kps[i][1].get<int>()};
    const auto it = actual.find(xy);
    ASSERT_NE(it, actual.end()) << "golden keypoint " << i << " at (" << xy.first << ", " << xy.second
                                << ") is missing";
    EXPECT_NEAR(it->second, s, 1e-4 * s) << "score of keypoint " << i;
    ++checked;
  }
  EXPECT_GT(checked, static_cast<int>(kps.size()) * 9 / 10);
  // The strongest keypoints come first in both; their descriptors must agree.
  const auto& desc = expected.at("descriptors");
  for (std::size_t i = 0; i < desc.size(); ++i) {
    ASSERT_EQ(f.keypoints[i].x(), kps[i][0].get<float>());
    ASSERT_EQ(f.keypoints[i].y(), kps[i][1].get<float>());
    const auto d = f.descriptor(i);
    ASSERT_EQ(d.size(), desc[i].size());
    for (std::size_t c = 0; c < d.size(); ++c) {
      const float e = desc[i][c].get<float>();
      EXPECT_NEAR(d[c], e, std::max(1e-3f, 1e-4f * std::abs(e))) << "descriptor " << i << " component " << c;
    }
  }
}

TEST(ShippedWeights, SuperPointReproducesTheGoldenKeypoints) {
  const auto g = golden();
  SuperPoint net(modelsDir() / g.at("superpoint_weights").get<std::string>(), superPointConfig(g));
  for (const auto& fr : g.at("frames")) {
    SCOPED_TRACE(fr.at("image").get<std::string>());
    const Features f = net.detectAndDescribe(frame(fr.at("image").get<std::string>()));
    EXPECT_EQ(f.image_width, fr.at("width").get<int>());
    EXPECT_EQ(f.image_height, fr.at("height").get<int>());
    expectKeypointsMatchGolden(f, fr);
  }
}

TEST(ShippedWeights, LightGlueReproducesTheGoldenMatches) {
  const auto g = golden();
  SuperPoint sp(modelsDir() / g.at("superpoint_weights").get<std::string>(), superPointConfig(g));
  const auto& frames = g.at("frames");
  const Features f0 = sp.detectAndDescribe(frame(frames[0].at("image").get<std::string>()));
  const Features f1 = sp.detectAndDescribe(frame(frames[1].at("image").get<std::string>()));

  const auto& lg = g.at("lightglue");
  auto config = LightGlueConfig::fromWeights(modelsDir() / g.at("lightglue_weights").get<std::string>());
  // The golden output was made with the engine's defaults; they must not have drifted either.
  EXPECT_FLOAT_EQ(config.filter_threshold, lg.at("filter_threshold").get<float>());
  EXPECT_FLOAT_EQ(config.depth_confidence, lg.at("depth_confidence").get<float>());
  EXPECT_FLOAT_EQ(config.width_confidence, lg.at("width_confidence").get<float>());
  LightGlue matcher(modelsDir() / g.at("lightglue_weights").get<std::string>(), config);
  const MatchResult result = matcher.match(f0, f1);

  const float threshold = config.filter_threshold;
  std::map<std::pair<int, int>, float> expected;
  for (const auto& m : lg.at("matches")) expected[{m[0].get<int>(), m[1].get<int>()}] = m[2].get<float>();
  ASSERT_GT(expected.size(), 30u) << "the golden pair should give plenty of matches";
  EXPECT_EQ(result.stop_layer, lg.at("stop_layer").get<int>());
  std::map<std::pair<int, int>, float> actual;
  for (const auto& m : result.matches) actual[{m.index0, m.index1}] = m.score;
  for (const auto& [pair, score] : expected) {
    if (score < threshold + 0.05f) continue;
    const auto it = actual.find(pair);
    ASSERT_NE(it, actual.end()) << "golden match " << pair.first << "-" << pair.second << " (score " << score
                                << ") is missing";
    EXPECT_NEAR(it->second, score, 1e-3f);
  }
  for (const auto& [pair, score] : actual) {
    if (expected.count(pair) == 0) {
      EXPECT_LT(score, threshold + 0.05f) << "unexpected match " << pair.first << "-" << pair.second;
    }
  }
}

}  // namespace
}  // namespace supervins::nn

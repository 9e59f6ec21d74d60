// Bad weight files give one clear error naming the tensor (missing tensor, wrong shape, wrong
// dtype, truncated file), never a crash or a silently wrong network.

#include <fstream>

#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/nn/lightglue.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/superpoint.h"
#include "support/test_support.h"

namespace supervins::nn {
namespace {

namespace fs = std::filesystem;

/// A tiny SuperPoint (widths 4, 4, 8, 8, 8; 16-d descriptors) with every tensor present.
std::vector<TensorToWrite> tinySuperPoint() {
  const char* names[12] = {"conv1a", "conv1b", "conv2a", "conv2b", "conv3a", "conv3b",
                           "conv4a", "conv4b", "convPa", "convPb", "convDa", "convDb"};
  const int in[12] = {1, 4, 4, 4, 4, 8, 8, 8, 8, 8, 8, 8};
  const int out[12] = {4, 4, 4, 4, 8, 8, 8, 8, 8, 65, 8, 16};
  std::vector<TensorToWrite> t;
  for (int i = 0; i < 12; ++i) {
    const int k = (i == 9 || i == 11) ? 1 : 3;
    t.push_back({std::string(names[i]) + ".weight",
                 {out[i], in[i], k, k},
                 std::vector<float>(static_cast<std::size_t>(out[i] * in[i] * k * k), 0.01f),
                 {}});
    t.push_back(
        {std::string(names[i]) + ".bias", {out[i]}, std::vector<float>(static_cast<std::size_t>(out[i]), 0.f), {}});
  }
  return t;
}

SuperPointConfig tinyConfig() {
  SuperPointConfig c;
  c.widths = {4, 4, 8, 8, 8};
  c.descriptor_dim = 16;
  return c;
}

std::string loadError(const fs::path& file) {
  try {
    SuperPoint net(file, tinyConfig());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WeightErrors, CompleteFileLoadsAndRuns) {
  const auto dir = supervins::test::scratchDir("w");
  writeSafetensors(dir / "ok.safetensors", tinySuperPoint());
  SuperPoint net(dir / "ok.safetensors", tinyConfig());
  const Features f = net.detectAndDescribe(cv::Mat(40, 48, CV_8UC1, cv::Scalar(100)));
  EXPECT_EQ(f.descriptor_dim, 16);
  EXPECT_EQ(f.image_width, 48);
}

TEST(WeightErrors, MissingTensorIsNamed) {
  const auto dir = supervins::test::scratchDir("w");
  auto t = tinySuperPoint();
  t.erase(t.begin() + 5);  // conv2a.bias
  writeSafetensors(dir / "missing.safetensors", t);
  const std::string e = loadError(dir / "missing.safetensors");
  EXPECT_NE(e.find("missing tensor 'conv2a.bias'"), std::string::npos) << e;
  EXPECT_NE(e.find("missing.safetensors"), std::string::npos) << e;
}

TEST(WeightErrors, WrongShapeIsNamedWithBothShapes) {
  const auto dir = supervins::test::scratchDir("w");
  auto t = tinySuperPoint();
  t[2].shape = {4, 2, 3, 3};  // conv1b.weight, same element count would be 72: make it differ
  t[2].f32.resize(72);
  writeSafetensors(dir / "shape.safetensors", t);
  const std::string e = loadError(dir / "shape.safetensors");
  EXPECT_NE(e.find("tensor 'conv1b.weight': shape [4, 2, 3, 3], expected [4, 4, 3, 3]"), std::string::npos) << e;
}

TEST(WeightErrors, WrongDtypeIsNamed) {
  const auto dir = supervins::test::scratchDir("w");
  auto t = tinySuperPoint();
  t[0].f32.clear();
  t[0].i64.assign(36, 1);  // conv1a.weight as I64
  writeSafetensors(dir / "dtype.safetensors", t);
  const std::string e = loadError(dir / "dtype.safetensors");
  EXPECT_NE(e.find("tensor 'conv1a.weight': dtype I64, expected F32"), std::string::npos) << e;
}

TEST(WeightErrors, TruncatedFileNamesTheTensorCut) {
  const auto dir = supervins::test::scratchDir("w");
  writeSafetensors(dir / "ok.safetensors", tinySuperPoint());
  const std::string bytes = supervins::test::readText(dir / "ok.safetensors");
  supervins::test::writeText(dir / "cut.safetensors", bytes.substr(0, bytes.size() - 100));
  const std::string e = loadError(dir / "cut.safetensors");
  EXPECT_NE(e.find("truncated file"), std::string::npos) << e;
  EXPECT_NE(e.find("tensor 'convPb."), std::string::npos) << e;  // the last tensor in name order
  supervins::test::writeText(dir / "header.safetensors", bytes.substr(0, 20));
  EXPECT_NE(loadError(dir / "header.safetensors").find("truncated"), std::string::npos);
}

TEST(WeightErrors, NotASafetensorsFile) {
  const auto dir = supervins::test::scratchDir("w");
  supervins::test::writeText(dir / "text.safetensors", "hello world, this is not a weights file");
  EXPECT_NE(loadError(dir / "text.safetensors").find("text.safetensors"), std::string::npos);
  EXPECT_NE(loadError(dir / "absent.safetensors").find("cannot open"), std::string::npos);
}

TEST(WeightErrors, LightGlueNeedsConfidenceHeadsOnlyForAdaptiveDepth) {
  // A 1-layer LightGlue without token confidence: fine at fixed depth; adaptive depth needs
  // token_confidence for every layer but the last, and a 2-layer file without it is rejected.
  const auto dir = supervins::test::scratchDir("w");
  const int d = 8;
  std::vector<TensorToWrite> t;
  const auto lin = [&](const std::string& name, int out, int in) {
    t.push_back({name + ".weight", {out, in}, std::vector<float>(static_cast<std::size_t>(out * in), 0.1f), {}});
    t.push_back({name + ".bias", {out}, std::vector<float>(static_cast<std::size_t>(out), 0.f), {}});
  };
  for (int i = 0; i < 2; ++i) {
    const std::string s = "transformers." + std::to_string(i) + ".self_attn.",
                      c = "transformers." + std::to_string(i) + ".cross_attn.";
    lin(s + "Wqkv", 3 * d, d);
    lin(s + "out_proj", d, d);
    lin(s + "ffn.0", 2 * d, 2 * d);
    lin(s + "ffn.1", 2 * d, 1);  // placeholder, replaced below
    t.pop_back();
    t.pop_back();
    t.push_back({s + "ffn.1.weight", {2 * d}, std::vector<float>(2 * d, 1.f), {}});
    t.push_back({s + "ffn.1.bias", {2 * d}, std::vector<float>(2 * d, 0.f), {}});
    lin(s + "ffn.3", d, 2 * d);
    lin(c + "to_qk", d, d);
    lin(c + "to_v", d, d);
    lin(c + "to_out", d, d);
    lin(c + "ffn.0", 2 * d, 2 * d);
    t.push_back({c + "ffn.1.weight", {2 * d}, std::vector<float>(2 * d, 1.f), {}});
    t.push_back({c + "ffn.1.bias", {2 * d}, std::vector<float>(2 * d, 0.f), {}});
    lin(c + "ffn.3", d, 2 * d);
    lin("log_assignment." + std::to_string(i) + ".final_proj", d, d);
    lin("log_assignment." + std::to_string(i) + ".matchability", 1, d);
  }
  t.push_back({"posenc.Wr.weight", {d / 4, 2}, std::vector<float>(d / 2, 0.5f), {}});  // 2 heads of 4
  writeSafetensors(dir / "lg.safetensors", t);
  auto config = LightGlueConfig::fromWeights(dir / "lg.safetensors");
  EXPECT_EQ(config.n_layers, 2);
  EXPECT_EQ(config.num_heads, 2);
  config.depth_confidence = -1;
  EXPECT_NO_THROW(LightGlue(dir / "lg.safetensors", config));
  config.depth_confidence = 0.95f;
  try {
    LightGlue glue(dir / "lg.safetensors", config);
    ADD_FAILURE() << "adaptive depth without token_confidence should be rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing tensor 'token_confidence.0.token.0.weight'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace supervins::nn

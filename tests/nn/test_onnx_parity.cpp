// Third-party parity: our XFeat and LightGlue code loaded with the real pretrained XFeat and
// LighterGlue-L3 weights (../shared/weights, converted from their ONNX files by
// training/onnx_to_safetensors.py) against ONNX Runtime running those same ONNX files on the
// same inputs (two real EuRoC V1_01 frames). ONNX Runtime is the npm package onnxruntime-node,
// a test oracle only (tests/nn/oracle). Skips with a message when ../shared, node, the oracle or
// Debian's python3-onnx is absent.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nn_test_support.h"
#include "supervins/nn/lightglue.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/xfeat.h"
#include "support/test_support.h"

namespace supervins::nn {
namespace {

namespace fs = std::filesystem;

std::optional<std::string> oracleMissing() {
  if (supervins::test::runCommand("node --version").exit_code != 0) return "node is not installed";
  if (!fs::exists(fs::path(SUPERVINS_NN_ORACLE_DIR) / "node_modules" / "onnxruntime-node" / "package.json"))
    return std::string("the onnxruntime-node oracle is not installed in ") + SUPERVINS_NN_ORACLE_DIR +
           " (needs npm at configure time)";
  if (supervins::test::runCommand("/usr/bin/python3 -c 'import onnx'").exit_code != 0)
    return "Debian's python3-onnx is not installed";
  return std::nullopt;
}

void runOracle(const fs::path& model, const fs::path& inputs, const fs::path& outputs) {
  const auto r = supervins::test::runCommand("node " + (fs::path(SUPERVINS_NN_ORACLE_DIR) / "run_onnx.js").string() +
                                             " " + model.string() + " " + inputs.string() + " " + outputs.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

void convertOnnx(const fs::path& model, const fs::path& out) {
  const auto script = supervins::test::sourceDir() / "training" / "onnx_to_safetensors.py";
  const auto r =
      supervins::test::runCommand("/usr/bin/python3 " + script.string() + " " + model.string() + " " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

/// Two V1_01 frames resized to the fixed 360 x 640 (w x h) input of the XFeat export.
std::vector<cv::Mat> frames(const fs::path& euroc) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(euroc / "mav0" / "cam0" / "data")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> out;
  for (const std::size_t i : {std::size_t{10}, std::size_t{14}}) {
    cv::Mat img = cv::imread(files.at(i).string(), cv::IMREAD_GRAYSCALE), resized;
    cv::resize(img, resized, cv::Size(360, 640), 0, 0, cv::INTER_AREA);
    out.push_back(resized);
  }
  return out;
}

struct OrtFeatures {
  std::vector<float> keypoints, descriptors, scores;
};

OrtFeatures ortXFeat(const fs::path& model, const cv::Mat& gray, const fs::path& dir) {
  TensorToWrite image{"images", {1, 3, gray.rows, gray.cols}, {}, {}};
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < gray.rows; ++y)
      for (int x = 0; x < gray.cols; ++x) image.f32.push_back(static_cast<float>(gray.at<unsigned char>(y, x)) / 255.f);
  writeSafetensors(dir / "xfeat_in.safetensors", {image});
  runOracle(model, dir / "xfeat_in.safetensors", dir / "xfeat_out.safetensors");
  const auto out = SafetensorsFile::open(dir / "xfeat_out.safetensors");
  return {out.floats("keypoints"), out.floats("descriptors"), out.floats("scores")};
}

class OnnxParity : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto reason = oracleMissing()) GTEST_SKIP() << *reason;
  }
};

TEST_F(OnnxParity, XFeatMatchesOnnxRuntimeOnRealFrames) {
  SUPERVINS_REQUIRE_SHARED(model, "weights/xfeat_lightglue_onnx/xfeat_1024_640x360.onnx");
  SUPERVINS_REQUIRE_SHARED(euroc, "data/real/kimera_micro_euroc_V1_01");
  const auto dir = supervins::test::scratchDir("xfeat");
  convertOnnx(model, dir / "xfeat.safetensors");
  XFeatConfig config;
  config.max_keypoints = 1024;  // the export's top-k
  XFeat xfeat(dir / "xfeat.safetensors", config);
  for (const cv::Mat& gray : frames(euroc)) {
    const OrtFeatures ort = ortXFeat(model, gray, dir);
    const Features ours = xfeat.detectAndDescribe(gray);
    ASSERT_GT(ort.scores.size(), 500u);
    ASSERT_EQ(ours.size(), ort.scores.size());
    // Same keypoints; the order of equal scores is arbitrary in ORT's TopK, so pair by position.
    std::map<std::pair<float, float>, std::size_t> by_position;
    for (std::size_t i = 0; i < ort.scores.size(); ++i)
      by_position[{ort.keypoints[2 * i], ort.keypoints[2 * i + 1]}] = i;
    std::vector<float> our_scores, ort_scores, our_desc, ort_desc;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      const auto it = by_position.find({ours.keypoints[i].x(), ours.keypoints[i].y()});
      ASSERT_NE(it, by_position.end()) << "keypoint " << ours.keypoints[i].transpose() << " not in ONNX Runtime's set";
      our_scores.push_back(ours.scores[i]);
      ort_scores.push_back(ort.scores[it->second]);
      const auto d = ours.descriptor(i);
      our_desc.insert(our_desc.end(), d.begin(), d.end());
      ort_desc.insert(ort_desc.end(), ort.descriptors.begin() + static_cast<std::ptrdiff_t>(64 * it->second),
                      ort.descriptors.begin() + static_cast<std::ptrdiff_t>(64 * (it->second + 1)));
    }
    const double score_error = test::maxRelativeError(our_scores, ort_scores, 1e-3);
    const double desc_error = test::maxRelativeError(our_desc, ort_desc, 0.0125);
    std::printf("XFeat vs ONNX Runtime: %zu keypoints, max relative error scores %.2e, descriptors %.2e\n", ours.size(),
                score_error, desc_error);
    EXPECT_LE(score_error, 1e-4);
    EXPECT_LE(desc_error, 1e-3);
  }
}

TEST_F(OnnxParity, LighterGlueL3MatchesOnnxRuntimeOnRealFrames) {
  SUPERVINS_REQUIRE_SHARED(xfeat_model, "weights/xfeat_lightglue_onnx/xfeat_1024_640x360.onnx");
  SUPERVINS_REQUIRE_SHARED(model, "weights/xfeat_lightglue_onnx/lighterglue_L3.onnx");
  SUPERVINS_REQUIRE_SHARED(euroc, "data/real/kimera_micro_euroc_V1_01");
  const auto dir = supervins::test::scratchDir("lighterglue");
  convertOnnx(model, dir / "lighterglue_L3.safetensors");
  const auto images = frames(euroc);
  const OrtFeatures f0 = ortXFeat(xfeat_model, images[0], dir), f1 = ortXFeat(xfeat_model, images[1], dir);

  // The export takes keypoints already normalised (centred, divided by half the longer side).
  const Eigen::Vector2i size(images[0].cols, images[0].rows);
  const auto normalised = [&](const std::vector<float>& k) {
    TensorToWrite t{"", {1, static_cast<std::int64_t>(k.size() / 2), 2}, {}, {}};
    const Eigen::Vector2f shift = size.cast<float>() / 2.f;
    const float scale = size.cast<float>().maxCoeff() / 2.f;
    for (std::size_t i = 0; i + 1 < k.size(); i += 2) {
      const Eigen::Vector2f n = (Eigen::Vector2f(k[i], k[i + 1]) - shift) / scale;
      t.f32.insert(t.f32.end(), {n.x(), n.y()});
    }
    return t;
  };
  auto k0 = normalised(f0.keypoints), k1 = normalised(f1.keypoints);
  k0.name = "kpts0";
  k1.name = "kpts1";
  const TensorToWrite d0{"desc0", {1, static_cast<std::int64_t>(f0.scores.size()), 64}, f0.descriptors, {}};
  const TensorToWrite d1{"desc1", {1, static_cast<std::int64_t>(f1.scores.size()), 64}, f1.descriptors, {}};
  writeSafetensors(dir / "lg_in.safetensors", {k0, k1, d0, d1});
  runOracle(model, dir / "lg_in.safetensors", dir / "lg_out.safetensors");
  const auto ort = SafetensorsFile::open(dir / "lg_out.safetensors");
  const auto ort_matches = ort.integers("matches");
  const auto ort_scores = ort.floats("scores");

  auto config = LightGlueConfig::fromWeights(dir / "lighterglue_L3.safetensors");
  ASSERT_EQ(config.n_layers, 3);
  ASSERT_EQ(config.descriptor_dim, 96);
  config.depth_confidence = -1;  // the export has no confidence heads
  config.width_confidence = -1;
  config.filter_threshold = 0.f;  // the export keeps every mutual nearest neighbour
  LightGlue glue(dir / "lighterglue_L3.safetensors", config);
  const auto points = [](const std::vector<float>& k) {
    std::vector<Eigen::Vector2f> p;
    for (std::size_t i = 0; i + 1 < k.size(); i += 2) p.emplace_back(k[i], k[i + 1]);
    return p;
  };
  MatchResult ours;
  glue.match(points(f0.keypoints), f0.descriptors.data(), size, points(f1.keypoints), f1.descriptors.data(), size,
             ours);

  std::map<std::pair<int, int>, float> expected;
  for (std::size_t i = 0; i < ort_scores.size(); ++i)
    expected[{static_cast<int>(ort_matches[2 * i]), static_cast<int>(ort_matches[2 * i + 1])}] = ort_scores[i];
  ASSERT_GT(expected.size(), 200u);
  std::vector<float> a, b;
  std::size_t common = 0;
  for (const auto& m : ours.matches) {
    const auto it = expected.find({m.index0, m.index1});
    if (it == expected.end()) continue;
    ++common;
    a.push_back(m.score);
    b.push_back(it->second);
  }
  const double score_error = test::maxRelativeError(a, b, 1e-3);
  std::printf("LighterGlue-L3 vs ONNX Runtime: %zu / %zu matches in common (ours %zu), max relative score error %.2e\n",
              common, expected.size(), ours.matches.size(), score_error);
  EXPECT_EQ(common, expected.size());
  EXPECT_EQ(ours.matches.size(), expected.size());
  EXPECT_LE(score_error, 1e-3);
}

}  // namespace
}  // namespace supervins::nn

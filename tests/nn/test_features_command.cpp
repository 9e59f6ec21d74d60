// `supervins features` end to end: on two real V1_01 frames with the real XFeat + LighterGlue-L3
// weights (converted from ../shared/weights) a picture of both frames side by side comes out, and
// bad input exits 1 with a message naming the file; with the shipped weights and settings (no
// ../shared needed: the golden frames of tests/models) the JSON holds what the detector and
// LightGlue give, with the weights' detector settings, and --pairs runs many pairs in one call.

#include <algorithm>
#include <filesystem>

#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "supervins/nn/safetensors.h"
#include "supervins/nn/superpoint.h"
#include "support/test_support.h"

namespace supervins::nn {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> frames(const fs::path& euroc) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(euroc / "mav0" / "cam0" / "data")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// The shipped configs run bf16 convolutions, which oneDNN offers only on CPUs with AVX512; fp32
// everywhere else (the command's --precision override).
constexpr const char* kFp32 = " --precision fp32";

fs::path goldenFrame(int i) {
  return supervins::test::sourceDir() / "tests" / "models" / "data" / ("golden_frame" + std::to_string(i) + ".png");
}

nlohmann::json readJson(const fs::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return nlohmann::json::parse(in);
}

TEST(FeaturesCommand, DrawsXFeatLighterGlueMatchesOfTwoRealFrames) {
  SUPERVINS_REQUIRE_SHARED(weights, "weights/xfeat_lightglue_onnx");
  SUPERVINS_REQUIRE_SHARED(euroc, "data/real/kimera_micro_euroc_V1_01");
  if (supervins::test::runCommand("/usr/bin/python3 -c 'import onnx'").exit_code != 0)
    GTEST_SKIP() << "Debian's python3-onnx is not installed";
  const auto dir = supervins::test::scratchDir("features");
  const auto script = (supervins::test::sourceDir() / "training" / "onnx_to_safetensors.py").string();
  for (const auto& [onnx, out] : {std::pair{"xfeat_1024_640x360.onnx", "xfeat.safetensors"},
                                  std::pair{"lighterglue_L3.onnx", "lg.safetensors"}}) {
    const auto r = supervins::test::runCommand("/usr/bin/python3 " + script + " " + (weights / onnx).string() + " " +
                                               (dir / out).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto files = frames(euroc);
  const std::string bin = supervins::test::supervinsBinary().string();
  // XFeat's official setting: full resolution, 1024 keypoints.
  const auto r = supervins::test::runCommand(
      bin + " features --image " + files.at(20).string() + " --image " + files.at(24).string() +
      " --extractor xfeat --weights " + (dir / "xfeat.safetensors").string() + " --matcher-weights " +
      (dir / "lg.safetensors").string() + " --long-side 0 --max-keypoints 1024" + kFp32 + " --out " +
      (dir / "vis.png").string() + " --json " + (dir / "vis.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat picture = cv::imread((dir / "vis.png").string());
  ASSERT_FALSE(picture.empty());
  EXPECT_EQ(picture.cols, 2 * 752);
  EXPECT_EQ(picture.rows, 480);
  // Consecutive frames of a slow motion: most of 1024 keypoints should match.
  const auto doc = readJson(dir / "vis.json");
  EXPECT_EQ(doc.at("settings").at("extractor"), "xfeat");
  EXPECT_GT(doc.at("pairs").at(0).at("matches").size(), 400u) << r.output;

  const auto bad = supervins::test::runCommand(bin + " features --image " + files.at(20).string() + " --image " +
                                               (dir / "absent.png").string() + " --extractor xfeat --weights " +
                                               (dir / "xfeat.safetensors").string() + " --no-matcher --out " +
                                               (dir / "bad.png").string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("absent.png"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad.png"));
}

// Every match joins two existing keypoints with a probability the filter let through.
void expectConsistentPair(const nlohmann::json& pair, float match_threshold) {
  const auto n0 = pair.at("keypoints0").size(), n1 = pair.at("keypoints1").size();
  ASSERT_GT(pair.at("matches").size(), 30u) << "a small known motion should give plenty of matches";
  std::set<int> used0, used1;
  for (const auto& m : pair.at("matches")) {
    const int a = m[0].get<int>(), b = m[1].get<int>();
    const float p = m[2].get<float>();
    EXPECT_GE(a, 0);
    EXPECT_LT(static_cast<std::size_t>(a), n0);
    EXPECT_GE(b, 0);
    EXPECT_LT(static_cast<std::size_t>(b), n1);
    EXPECT_GE(p, match_threshold);
    EXPECT_LE(p, 1.0f);
    EXPECT_TRUE(used0.insert(a).second) << "keypoint " << a << " matched twice";
    EXPECT_TRUE(used1.insert(b).second) << "keypoint " << b << " matched twice";
  }
}

TEST(FeaturesCommand, JsonHoldsTheShippedDetectorsKeypointsMatchesAndKltWithRunsSettings) {
  const auto dir = supervins::test::scratchDir("features_json");
  const std::string bin = supervins::test::supervinsBinary().string();
  // fp32: the shipped configs' nn_precision bf16 needs AVX512 (oneDNN), which not every test machine has.
  const auto r = supervins::test::runCommand(bin + " features --image " + goldenFrame(0).string() + " --image " +
                                             goldenFrame(1).string() + kFp32 + " --klt --json " +
                                             (dir / "f.json").string() + " --out " + (dir / "f.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "f.png"));
  const auto doc = readJson(dir / "f.json");
  const auto& settings = doc.at("settings");
  // The shipped weights, and the detector settings they were evaluated with (their metadata),
  // which the run configs use too: not the engine's official default threshold (0.0005).
  const auto weights = supervins::test::sourceDir() / "models" / "superpoint_supervins.safetensors";
  EXPECT_EQ(fs::canonical(settings.at("weights").get<std::string>()), fs::canonical(weights));
  const auto weights_file = SafetensorsFile::open(weights);
  const auto& meta = weights_file.metadata();
  EXPECT_FLOAT_EQ(settings.at("keypoint_threshold").get<float>(), std::stof(meta.at("keypoint_threshold")));
  EXPECT_EQ(settings.at("nms_radius").get<int>(), std::stoi(meta.at("nms_radius")));

  // The keypoints are the detector's: the engine run here with the reported settings gives the
  // same count, positions and scores (the 320x240 frames are below the long side: no resize).
  ASSERT_EQ(doc.at("pairs").size(), 1u);
  const auto& pair = doc.at("pairs")[0];
  EXPECT_EQ(pair.at("network_size0"), nlohmann::json::array({320, 240}));
  auto config = SuperPointConfig::fromWeights(weights);
  config.max_keypoints = settings.at("max_keypoints").get<int>();
  config.keypoint_threshold = settings.at("keypoint_threshold").get<float>();
  config.nms_radius = settings.at("nms_radius").get<int>();
  config.min_keypoints = settings.at("min_keypoints").get<int>();
  config.keypoint_threshold_min = settings.at("keypoint_threshold_min").get<float>();
  config.subpixel = parseSubpixelRefinement(settings.at("subpixel").get<std::string>());
  config.subpixel_window = settings.at("subpixel_window").get<int>();
  config.precision = parsePrecision(settings.at("precision").get<std::string>());
  SuperPoint net(weights, config);
  for (int i = 0; i < 2; ++i) {
    const Features f = net.detectAndDescribe(cv::imread(goldenFrame(i).string(), cv::IMREAD_GRAYSCALE));
    const auto& kps = pair.at("keypoints" + std::to_string(i));
    ASSERT_EQ(kps.size(), f.size()) << "image " << i;
    ASSERT_GT(f.size(), 50u);
    for (std::size_t j = 0; j < f.size(); ++j) {
      EXPECT_NEAR(kps[j][0].get<double>(), f.keypoints[j].x(), 1e-3) << "keypoint " << j;
      EXPECT_NEAR(kps[j][1].get<double>(), f.keypoints[j].y(), 1e-3) << "keypoint " << j;
      EXPECT_NEAR(kps[j][2].get<double>(), f.scores[j], 1e-6) << "keypoint " << j;
    }
  }
  expectConsistentPair(pair, settings.at("match_threshold").get<float>());

  // KLT: corners of the first image followed into the second, at most max_cnt, inside both.
  const auto& klt = pair.at("klt");
  ASSERT_GT(klt.size(), 30u);
  EXPECT_LE(klt.size(), static_cast<std::size_t>(settings.at("klt").at("max_cnt").get<int>()));
  for (const auto& c : klt) {
    ASSERT_EQ(c.size(), 4u);
    for (int k = 0; k < 4; ++k) {
      EXPECT_GE(c[k].get<double>(), -0.5);
      EXPECT_LE(c[k].get<double>(), (k % 2 == 0 ? 320 : 240) - 0.5);
    }
  }
}

TEST(FeaturesCommand, PairsListRunsManyPairsInOneCallAndNamesTheBadLine) {
  const auto dir = supervins::test::scratchDir("features_pairs");
  fs::copy_file(goldenFrame(1), dir / "second.png");
  // A comment, a blank line, an absolute pair and one relative to the list's folder.
  supervins::test::writeText(dir / "pairs.txt", "# first second\n\n" + goldenFrame(0).string() + " " +
                                                    goldenFrame(1).string() + "\n" + goldenFrame(1).string() +
                                                    "   second.png\n");
  const std::string bin = supervins::test::supervinsBinary().string();
  const auto r = supervins::test::runCommand(bin + " features --pairs " + (dir / "pairs.txt").string() + kFp32 +
                                             " --json " + (dir / "all.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = readJson(dir / "all.json");
  ASSERT_EQ(doc.at("pairs").size(), 2u);
  const auto& first = doc.at("pairs")[0];
  const auto& same = doc.at("pairs")[1];
  expectConsistentPair(first, doc.at("settings").at("match_threshold").get<float>());
  // The second pair is one image with itself: every keypoint is found again at the same place.
  EXPECT_EQ(same.at("keypoints0"), same.at("keypoints1"));
  EXPECT_FALSE(same.contains("klt"));

  // The same pair alone gives the same output as inside the list.
  const auto single =
      supervins::test::runCommand(bin + " features --image " + goldenFrame(0).string() + " --image " +
                                  goldenFrame(1).string() + kFp32 + " --json " + (dir / "one.json").string());
  ASSERT_EQ(single.exit_code, 0) << single.output;
  const auto one = readJson(dir / "one.json").at("pairs")[0];
  EXPECT_EQ(one.at("keypoints0"), first.at("keypoints0"));
  EXPECT_EQ(one.at("matches"), first.at("matches"));

  // Bad lines name the list and the line, exit 1, and write no JSON.
  supervins::test::writeText(
      dir / "bad.txt", goldenFrame(0).string() + " " + goldenFrame(1).string() + "\n" + goldenFrame(0).string() + "\n");
  const auto bad = supervins::test::runCommand(bin + " features --pairs " + (dir / "bad.txt").string() + kFp32 +
                                               " --json " + (dir / "bad.json").string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("bad.txt:2"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad.json"));
  supervins::test::writeText(dir / "missing.txt", goldenFrame(0).string() + " absent.png\n");
  const auto missing = supervins::test::runCommand(bin + " features --pairs " + (dir / "missing.txt").string() + kFp32 +
                                                   " --json " + (dir / "missing.json").string());
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("missing.txt:1"), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("absent.png"), std::string::npos) << missing.output;

  // A wrong command line exits 2.
  EXPECT_EQ(supervins::test::runCommand(bin + " features --json " + (dir / "x.json").string()).exit_code, 2);
  EXPECT_EQ(supervins::test::runCommand(bin + " features --pairs " + (dir / "pairs.txt").string() + " --out " +
                                        (dir / "x.png").string())
                .exit_code,
            2);
  EXPECT_EQ(supervins::test::runCommand(bin + " features --image " + goldenFrame(0).string() + " --image " +
                                        goldenFrame(1).string() + " --subpixel softargmax")
                .exit_code,
            2);
}

}  // namespace
}  // namespace supervins::nn

// `supervins features` end to end on two real V1_01 frames with the real XFeat + LighterGlue-L3
// weights (converted from ../shared/weights): a picture of both frames side by side comes out,
// and bad input exits 1 with a message naming the file.

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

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
  const auto r = supervins::test::runCommand(
      bin + " features --image " + files.at(20).string() + " --image " + files.at(24).string() +
      " --extractor xfeat --weights " + (dir / "xfeat.safetensors").string() + " --matcher-weights " +
      (dir / "lg.safetensors").string() + " --out " + (dir / "vis.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat picture = cv::imread((dir / "vis.png").string());
  ASSERT_FALSE(picture.empty());
  EXPECT_EQ(picture.cols, 2 * 752);
  EXPECT_EQ(picture.rows, 480);
  // Consecutive frames of a slow motion: most of 1024 keypoints should match.
  const auto pos = r.output.find("lightglue: ");
  ASSERT_NE(pos, std::string::npos) << r.output;
  EXPECT_GT(std::stoi(r.output.substr(pos + 11)), 400) << r.output;

  const auto bad = supervins::test::runCommand(
      bin + " features --image " + files.at(20).string() + " --image " + (dir / "absent.png").string() +
      " --extractor xfeat --weights " + (dir / "xfeat.safetensors").string() + " --out " + (dir / "bad.png").string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("absent.png"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad.png"));
}

}  // namespace
}  // namespace supervins::nn

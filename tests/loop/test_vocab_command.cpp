// `supervins vocab train / info / convert` as a user runs them: on images written by the test
// (and on the real V1_01 clip when ../shared has it), with the clear errors bad input gets.

#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/loop/vocabulary.h"
#include "support/test_support.h"

namespace supervins::loop {
namespace {

namespace fs = std::filesystem;
using supervins::test::runCommand;

std::string bin() {
  return supervins::test::supervinsBinary().string();
}

// Textured images (blurred noise) that SIFT finds plenty of keypoints in.
fs::path writeImages(const fs::path& dir, int count) {
  cv::RNG rng(7);
  for (int i = 0; i < count; ++i) {
    cv::Mat noise(240, 320, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
    cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
    cv::imwrite((dir / ("img" + std::to_string(i) + ".png")).string(), noise);
  }
  return dir;
}

TEST(VocabCommand, TrainsInspectsAndConverts) {
  const auto dir = supervins::test::scratchDir("vocab");
  writeImages(dir, 6);
  const auto voc = dir / "voc.bin";
  const auto train = runCommand(bin() + " vocab train --images '" + (dir / "*.png").string() +
                                "' --extractor sift --max-features 300 --k 5 --levels 3 --out " + voc.string());
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("vocab: extracted 6/6 images"), std::string::npos) << train.output;
  EXPECT_NE(train.output.find("level 3/3 done"), std::string::npos) << train.output;
  const Vocabulary v = Vocabulary::load(voc);
  EXPECT_EQ(v.kind(), (DescriptorKind{"sift", 128}));
  EXPECT_EQ(v.tree().branching, 5);
  EXPECT_EQ(v.tree().training_images, 6u);
  EXPECT_GT(v.wordCount(), 25u);  // 6 x 300 descriptors into up to 125 words
  EXPECT_LE(v.wordCount(), 125u);

  const auto info = runCommand(bin() + " vocab info " + voc.string());
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("descriptors sift (128-d)"), std::string::npos) << info.output;

  const auto to_text = runCommand(bin() + " vocab convert " + voc.string() + " " + (dir / "voc.txt").string());
  ASSERT_EQ(to_text.exit_code, 0) << to_text.output;
  const auto back =
      runCommand(bin() + " vocab convert " + (dir / "voc.txt").string() + " " + (dir / "back.bin").string());
  ASSERT_EQ(back.exit_code, 0) << back.output;
  EXPECT_EQ(supervins::test::readText(voc), supervins::test::readText(dir / "back.bin"));
}

TEST(VocabCommand, BadInputGivesOneClearLine) {
  const auto dir = supervins::test::scratchDir("vocab");
  const auto none = runCommand(bin() + " vocab train --images '" + (dir / "*.png").string() +
                               "' --extractor sift --out " + (dir / "v.bin").string());
  EXPECT_EQ(none.exit_code, 1) << none.output;
  EXPECT_NE(none.output.find("matches no file"), std::string::npos) << none.output;

  writeImages(dir, 1);
  const auto no_weights = runCommand(bin() + " vocab train --images '" + (dir / "*.png").string() +
                                     "' --extractor superpoint --out " + (dir / "v.bin").string());
  EXPECT_EQ(no_weights.exit_code, 1) << no_weights.output;
  EXPECT_NE(no_weights.output.find("needs its weights"), std::string::npos) << no_weights.output;

  const auto no_out = runCommand(bin() + " vocab train --images '" + (dir / "*.png").string() + "' --extractor sift");
  EXPECT_EQ(no_out.exit_code, 2) << no_out.output;

  supervins::test::writeText(dir / "cut.bin", "SVINSVOC\x01");
  const auto cut = runCommand(bin() + " vocab info " + (dir / "cut.bin").string());
  EXPECT_EQ(cut.exit_code, 1) << cut.output;
  EXPECT_NE(cut.output.find("truncated vocabulary file"), std::string::npos) << cut.output;
  EXPECT_FALSE(fs::exists(dir / "v.bin")) << "a failed run must not leave a file";
}

TEST(VocabCommand, TrainsOnTheRealEurocClip) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/kimera_micro_euroc_V1_01");
  const auto dir = supervins::test::scratchDir("vocab");
  const auto voc = dir / "v101.bin";
  const auto train =
      runCommand(bin() + " vocab train --dataset " + clip.string() +
                 " --every 10 --extractor sift --max-features 400 --k 8 --levels 3 --out " + voc.string());
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const Vocabulary v = Vocabulary::load(voc);
  EXPECT_EQ(v.tree().training_images, 10u);  // 95 frames, every 10th
  EXPECT_GT(v.wordCount(), 256u);            // 4000 real descriptors fill most of 8^3 = 512 words
}

}  // namespace
}  // namespace supervins::loop

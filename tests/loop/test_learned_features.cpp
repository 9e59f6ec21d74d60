// Loop closure with the real pretrained learned features in ../shared (XFeat and LighterGlue,
// Apache-2.0, converted from their ONNX exports by training/onnx_to_safetensors.py): a
// vocabulary trained on XFeat descriptors of the real V1_01 clip, and LighterGlue as the loop
// matcher between two real frames. Skipped with a message when ../shared or Debian's python3
// with onnx is absent; with both present, a failed conversion is a failure.

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"
#include "supervins/loop/descriptor_extractor.h"
#include "supervins/loop/lightglue_keyframe_matcher.h"
#include "supervins/loop/vocabulary.h"
#include "support/test_support.h"

namespace supervins::loop {
namespace {

namespace fs = std::filesystem;

// Why the ONNX conversion cannot run here (Debian's python3 or python3-onnx absent: a skip), or
// nothing when it can; then a failed conversion is a test failure, not a skip.
std::optional<std::string> conversionUnavailable() {
  if (!fs::exists("/usr/bin/python3")) return "/usr/bin/python3 is absent";
  if (supervins::test::runCommand("/usr/bin/python3 -c 'import onnx'").exit_code != 0)
    return "Debian's python3-onnx is not installed";
  return std::nullopt;
}

// Converts an ONNX export to safetensors once per build folder (the conversion takes seconds,
// the file never changes); returns false (and the reason) when it fails.
bool convert(const fs::path& onnx, const fs::path& out, std::string& why) {
  if (fs::exists(out)) return true;
  fs::create_directories(out.parent_path());
  const auto script = supervins::test::sourceDir() / "training" / "onnx_to_safetensors.py";
  // Each process converts into its own file and renames it into place: ctest runs the tests of
  // this file in parallel, and two of them converting into one shared ".partial" raced (one
  // renamed the other's file away: "cannot rename: No such file or directory").
  const fs::path partial = out.string() + ".partial." + std::to_string(::getpid());
  const auto r =
      supervins::test::runCommand("/usr/bin/python3 " + script.string() + " " + onnx.string() + " " + partial.string());
  why = r.output;
  if (r.exit_code != 0) return false;
  fs::rename(partial, out);
  return true;
}

fs::path weightCache() {
  return supervins::test::binaryDir() / "test_cache" / "loop";
}

std::vector<fs::path> clipFrames(const fs::path& clip) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(clip / "mav0" / "cam0" / "data")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(LearnedFeatures, XFeatVocabularyOnTheRealClip) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/kimera_micro_euroc_V1_01");
  SUPERVINS_REQUIRE_SHARED(onnx, "weights/xfeat_lightglue_onnx/xfeat_1024_640x360.onnx");
  const auto dir = supervins::test::scratchDir("xfeat");
  const auto weights = weightCache() / "xfeat.safetensors";
  if (const auto reason = conversionUnavailable()) GTEST_SKIP() << "cannot convert the XFeat weights: " << *reason;
  std::string why;
  ASSERT_TRUE(convert(onnx, weights, why)) << "converting " << onnx << " failed: " << why;
  const auto voc = dir / "xfeat_voc.bin";
  const auto train =
      supervins::test::runCommand(supervins::test::supervinsBinary().string() + " vocab train --dataset " +
                                  clip.string() + " --every 10 --extractor xfeat --weights " + weights.string() +
                                  " --max-features 500 --k 8 --levels 3 --out " + voc.string());
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const Vocabulary v = Vocabulary::load(voc);
  EXPECT_EQ(v.kind(), (DescriptorKind{"xfeat", 64}));
  EXPECT_EQ(v.tree().training_images, 10u);  // 95 frames, every 10th
  EXPECT_GT(v.wordCount(), 256u);            // ~5000 descriptors fill most of 8^3 words

  // Scores fall with the distance between views, and another scene (a random texture) scores
  // lower still: the ordering loop detection lives on. (How far apart they are depends on the
  // vocabulary size: with 8^3 words from ten images even unrelated images share common words;
  // measured 0.51 / 0.23 / 0.16 on the 2-core dev machine.)
  DescriptorExtractorOptions options;
  options.name = "xfeat";
  options.weights = weights;
  options.max_features = 500;
  auto xfeat = makeDescriptorExtractor(options);
  const auto frames = clipFrames(clip);
  const auto bowOf = [&](const cv::Mat& gray) {
    nn::Features f;
    xfeat->extract(gray, f);
    BowVector bow;
    v.transform(descriptorMatrix(f), bow);
    return bow;
  };
  const auto frame = [&](std::size_t i) { return bowOf(cv::imread(frames.at(i).string(), cv::IMREAD_GRAYSCALE)); };
  cv::Mat texture(480, 752, CV_8UC1);
  cv::RNG(3).fill(texture, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.0);
  cv::normalize(texture, texture, 0, 255, cv::NORM_MINMAX);
  const BowVector a = frame(40), b = frame(41), far = frame(90), other = bowOf(texture);
  const double near_score = l1Score(a, b), far_score = l1Score(a, far), other_score = l1Score(a, other);
  EXPECT_GT(near_score, far_score);
  EXPECT_GT(far_score, other_score) << "2.5 s apart " << far_score << ", another scene " << other_score;
}

TEST(LearnedFeatures, LighterGlueMatchesTwoRealKeyframes) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/kimera_micro_euroc_V1_01");
  SUPERVINS_REQUIRE_SHARED(xfeat_onnx, "weights/xfeat_lightglue_onnx/xfeat_1024_640x360.onnx");
  SUPERVINS_REQUIRE_SHARED(glue_onnx, "weights/xfeat_lightglue_onnx/lighterglue_L3.onnx");
  const auto xfeat_weights = weightCache() / "xfeat.safetensors";
  const auto glue_weights = weightCache() / "lighterglue_L3.safetensors";
  if (const auto reason = conversionUnavailable()) GTEST_SKIP() << "cannot convert the weights: " << *reason;
  std::string why;
  ASSERT_TRUE(convert(xfeat_onnx, xfeat_weights, why)) << "converting " << xfeat_onnx << " failed: " << why;
  ASSERT_TRUE(convert(glue_onnx, glue_weights, why)) << "converting " << glue_onnx << " failed: " << why;
  DescriptorExtractorOptions options;
  options.name = "xfeat";
  options.weights = xfeat_weights;
  options.max_features = 1024;
  auto xfeat = makeDescriptorExtractor(options);
  const auto frames = clipFrames(clip);
  const auto keyframe = [&](std::size_t i) {
    const cv::Mat gray = cv::imread(frames.at(i).string(), cv::IMREAD_GRAYSCALE);
    nn::Features f;
    xfeat->extract(gray, f);
    LoopKeyframe kf;
    kf.pixels = f.keypoints;
    kf.normalized.resize(f.size());
    kf.descriptors = CompactDescriptors::fromFloat(descriptorMatrix(f), DescriptorStorage::kInt8);
    kf.image_size = {gray.cols, gray.rows};
    return kf;
  };
  const LoopKeyframe k0 = keyframe(10), k1 = keyframe(20);  // 0.5 s apart
  auto config = nn::LightGlueConfig::fromWeights(glue_weights);
  config.depth_confidence = -1;  // the export has no confidence heads
  config.width_confidence = -1;
  EXPECT_THROW(LightGlueKeyframeMatcher(std::make_unique<nn::LightGlue>(glue_weights, config), 256), InputError);
  LightGlueKeyframeMatcher matcher(std::make_unique<nn::LightGlue>(glue_weights, config), 64);
  std::vector<KeyframeMatch> matches;
  matcher.match(k0, {}, k1, {}, matches);
  ASSERT_GT(matches.size(), 100u);
  // Matches of a static scene obey epipolar geometry. On the distorted images a true match can
  // sit a pixel or two off a single fundamental matrix near the borders, so the gate is 2 px
  // and 70 % of the matches must pass; random pairs would pass at a rate of a few percent.
  std::vector<cv::Point2f> p0, p1;
  for (const auto& m : matches) {
    p0.emplace_back(k0.pixels[m.query].x(), k0.pixels[m.query].y());
    p1.emplace_back(k1.pixels[m.candidate].x(), k1.pixels[m.candidate].y());
  }
  std::vector<uchar> inlier;
  cv::findFundamentalMat(p0, p1, cv::FM_RANSAC, 2.0, 0.999, inlier);
  const auto inliers = std::count(inlier.begin(), inlier.end(), 1);
  EXPECT_GT(inliers, static_cast<long>(0.7 * static_cast<double>(matches.size())))
      << inliers << " of " << matches.size();
}

}  // namespace
}  // namespace supervins::loop

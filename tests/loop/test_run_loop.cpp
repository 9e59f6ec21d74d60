// Loop closure as `supervins run` uses it: the shipped vocabulary, bad vocabulary and map files
// through the command, and a real run on the first 50 frames (2.5 s) of the EuRoC V1_01 clip
// that saves a map, and a second run over the same frames that relocalises into it.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/loop/descriptor_extractor.h"
#include "supervins/loop/loop_closure.h"
#include "supervins/loop/shipped_models.h"
#include "supervins/loop/vocabulary.h"
#include "supervins/loop/vocabulary_trainer.h"
#include "support/test_support.h"
#include "synthetic_descriptors.h"

namespace supervins::loop {
namespace {

namespace fs = std::filesystem;
using supervins::test::runCommand;

constexpr const char* kClip = "data/real/kimera_micro_euroc_V1_01";

std::string runLine(const fs::path& clip, const fs::path& dir, const std::string& extra) {
  return supervins::test::supervinsBinary().string() + " run --dataset " + clip.string() + " --config " +
         (supervins::test::sourceDir() / "config/euroc_stereo_imu.yaml").string() +
         " --progress 0 --deterministic --max-frames 50 --out " + (dir / "vio.tum").string() + " " + extra;
}

TEST(ShippedVocabulary, LoadsAndIsTheShippedExtractorsKind) {
  const fs::path path = shippedVocabularyPath();
  ASSERT_TRUE(fs::exists(path)) << path << " is not shipped (scripts/train_vocabulary.sh makes it)";
  // The size limit for a file kept in the repository.
  EXPECT_LE(fs::file_size(path), 30u * 1024 * 1024);
  const Vocabulary vocabulary = Vocabulary::load(path);
  // The descriptors `supervins run` feeds it by default: the shipped SuperPoint's.
  DescriptorExtractorOptions options;
  options.name = "superpoint";
  options.weights = shippedSuperPointWeightsPath();
  const auto extractor = makeDescriptorExtractor(options);
  EXPECT_EQ(vocabulary.kind(), extractor->kind())
      << "retrain the vocabulary (scripts/train_vocabulary.sh) after changing the SuperPoint weights";
  // Trained with k = 10, L = 5: a real tree, not a stub (at most 10^5 words; far more than a
  // level-3 tree's 10^3).
  EXPECT_EQ(vocabulary.tree().branching, 10);
  EXPECT_GT(vocabulary.wordCount(), 10000u);
  EXPECT_LE(vocabulary.wordCount(), 100000u);
  EXPECT_GT(vocabulary.tree().training_images, 100u);
}

// describeAt is how triangulated features get descriptors: it must give a keypoint's own
// descriptor at the keypoint, and follow the image content when the image moves.
TEST(SuperPointExtractor, DescribesArbitraryPointsInTheKeypointsSpace) {
  DescriptorExtractorOptions options;
  options.name = "superpoint";
  options.weights = shippedSuperPointWeightsPath();
  options.max_features = 300;
  const auto extractor = makeDescriptorExtractor(options);
  cv::Mat noise(240, 320, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  const int shift = 13;  // not a multiple of the 8-px descriptor cell
  const cv::Mat a = noise(cv::Rect(shift, 0, 300, 240)).clone();
  const cv::Mat b = noise(cv::Rect(0, 0, 300, 240)).clone();  // b(x) = a(x - shift)

  nn::Features fb;
  extractor->extract(b, fb);
  ASSERT_GT(fb.size(), 50u);
  std::vector<float> sampled;
  ASSERT_TRUE(extractor->describeAt(fb.keypoints, sampled));
  ASSERT_EQ(sampled.size(), fb.descriptors.size());
  float worst = 0.f;
  for (std::size_t i = 0; i < sampled.size(); ++i) worst = std::max(worst, std::abs(sampled[i] - fb.descriptors[i]));
  EXPECT_LT(worst, 1e-5f);  // the same bilinear sampling of the same map: float rounding only

  // The same points described in `a`, where they sit `shift` px further left, must look like
  // b's descriptors (mean cosine well above that of the unshifted, wrong spots).
  std::vector<Eigen::Vector2f> moved, unmoved;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < fb.size(); ++i) {
    const Eigen::Vector2f p = fb.keypoints[i] - Eigen::Vector2f(static_cast<float>(shift), 0.f);
    if (p.x() < 8.f) continue;  // near a's border the network sees different context
    moved.push_back(p);
    unmoved.push_back(fb.keypoints[i]);
    kept.push_back(i);
  }
  ASSERT_GT(kept.size(), 30u);
  nn::Features fa;
  extractor->extract(a, fa);
  std::vector<float> at_moved, at_unmoved;
  ASSERT_TRUE(extractor->describeAt(moved, at_moved));
  ASSERT_TRUE(extractor->describeAt(unmoved, at_unmoved));
  const int dim = fb.descriptor_dim;
  double right = 0.0, wrong = 0.0;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    for (int j = 0; j < dim; ++j) {
      const float d = fb.descriptors[kept[k] * static_cast<std::size_t>(dim) + static_cast<std::size_t>(j)];
      right += d * at_moved[k * static_cast<std::size_t>(dim) + static_cast<std::size_t>(j)];
      wrong += d * at_unmoved[k * static_cast<std::size_t>(dim) + static_cast<std::size_t>(j)];
    }
  }
  right /= static_cast<double>(kept.size());
  wrong /= static_cast<double>(kept.size());
  EXPECT_GT(right, 0.8) << "wrong spots: " << wrong;
  EXPECT_LT(wrong, right - 0.3);
}

TEST(RunLoop, ATruncatedVocabularyExitsWithOneNamingTheFile) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("run_loop_truncated");
  const fs::path cut = dir / "cut.bin";
  {
    std::ifstream in(shippedVocabularyPath(), std::ios::binary);
    std::vector<char> head(4096);
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    std::ofstream out(cut, std::ios::binary);
    out.write(head.data(), in.gcount());
  }
  const auto r =
      runCommand(runLine(clip, dir, "--out-loop " + (dir / "loop.tum").string() + " --vocabulary " + cut.string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(cut.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "loop.tum"));
  EXPECT_FALSE(fs::exists(dir / "vio.tum"));
}

TEST(RunLoop, AMapOfAnotherExtractorExitsWithOne) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("run_loop_other_map");
  // A map made with 32-d "xfeat" descriptors (its own vocabulary, one keyframe).
  std::mt19937_64 rng(3);
  TrainingSet set(DescriptorKind{"xfeat", 32});
  set.addImage(synthetic::randomDescriptors(300, 32, rng));
  VocabularyTrainingOptions training;
  training.levels = 2;
  auto other = std::make_shared<const Vocabulary>(trainVocabulary(set, training));
  LoopClosureConfig config;
  config.asynchronous = false;
  {
    LoopClosure loop(other, config);
    LoopKeyframeInput kf;
    kf.t = 1;
    kf.image_size = Eigen::Vector2i(752, 480);
    kf.descriptors = synthetic::randomDescriptors(50, 32, rng);
    for (int i = 0; i < 50; ++i) {
      kf.pixels.emplace_back(10.f + static_cast<float>(i), 20.f);
      kf.normalized.emplace_back(0.01 * i, 0.02);
      kf.points_world.emplace_back(0.01 * i, 0.02, 1.0);
    }
    loop.addKeyframe(kf);
    loop.saveMap(dir / "xfeat.map");
  }
  const auto r = runCommand(runLine(clip, dir, "--load-map " + (dir / "xfeat.map").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("xfeat (32-d)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xfeat.map"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "vio.tum"));
}

TEST(RunLoop, AVocabularyOfAnotherExtractorExitsWithOne) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("run_loop_other_vocabulary");
  std::mt19937_64 rng(4);
  TrainingSet set(DescriptorKind{"sift", 128});
  set.addImage(synthetic::randomDescriptors(300, 128, rng));
  VocabularyTrainingOptions training;
  training.levels = 2;
  trainVocabulary(set, training).save(dir / "sift.bin");
  const auto r = runCommand(
      runLine(clip, dir, "--out-loop " + (dir / "l.tum").string() + " --vocabulary " + (dir / "sift.bin").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("trained on sift (128-d) descriptors"), std::string::npos) << r.output;
}

// The first run saves its keyframes as a map; a second run over the very same frames must find
// itself in it (relocalisation), and then its corrected trajectory lies on the first run's.
TEST(RunLoop, ASavedMapOfTheClipRelocalisesASecondRun) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("run_loop_map");
  // Every keyframe (no thinning): the second run must meet the map's keyframes again, and the
  // clip moves too little in 2.5 s for the default thinning to leave more than one or two.
  const std::string every = " --loop-min-distance 0 --loop-min-angle 0 --loop-min-interval 0";
  const auto first = runCommand(runLine(
      clip, dir, "--out-loop " + (dir / "loop1.tum").string() + " --save-map " + (dir / "clip.map").string() + every));
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("loop closure: "), std::string::npos) << first.output;
  ASSERT_TRUE(fs::exists(dir / "clip.map"));
  ASSERT_TRUE(fs::exists(dir / "loop1.loops.csv"));
  // A 2.5 s run cannot revisit a place 20 s older: the loop corrections are identity.
  const Trajectory vio1 = readTum(dir / "vio.tum");
  const Trajectory loop1 = readTum(dir / "loop1.tum");
  ASSERT_EQ(vio1.size(), loop1.size());
  for (std::size_t i = 0; i < vio1.size(); ++i) ASSERT_LT((vio1[i].p - loop1[i].p).norm(), 1e-9) << i;

  const auto second = runCommand(runLine(
      clip, dir, "--out-loop " + (dir / "loop2.tum").string() + " --load-map " + (dir / "clip.map").string() + every));
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("relocalised in the map"), std::string::npos) << second.output;
  const std::string events = supervins::test::readText(dir / "loop2.loops.csv");
  EXPECT_NE(events.find("relocalisation"), std::string::npos) << events;
  // The deterministic VIO of the second run is the first's; relocalised against its own
  // keyframes, the correction must be close to identity: within 5 cm (PnP on ~100 inliers at
  // 1-3 m gives centimetre-level relative poses; the pose graph spreads it over the run).
  const Trajectory loop2 = readTum(dir / "loop2.tum");
  ASSERT_EQ(loop2.size(), vio1.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < vio1.size(); ++i) worst = std::max(worst, (loop2[i].p - vio1[i].p).norm());
  EXPECT_LT(worst, 0.05);
}

// The threaded stage (worker thread for extraction, LoopClosure's own threads) on the clip:
// every keyframe handed on is processed before the outputs are written.
TEST(RunLoop, TheThreadedStageFinishesAndCorrectsEveryPose) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("run_loop_threaded");
  std::string line = runLine(clip, dir, "--out-loop " + (dir / "loop.tum").string());
  const auto deterministic = line.find(" --deterministic");
  ASSERT_NE(deterministic, std::string::npos);
  line.erase(deterministic, std::string(" --deterministic").size());
  const auto r = runCommand(line);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("loop closure: "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("loop closure: 0 keyframes"), std::string::npos) << r.output;
  const Trajectory vio = readTum(dir / "vio.tum");
  const Trajectory corrected = readTum(dir / "loop.tum");
  ASSERT_FALSE(vio.empty());
  ASSERT_EQ(corrected.size(), vio.size());
  for (std::size_t i = 0; i < vio.size(); ++i) EXPECT_EQ(corrected[i].t, vio[i].t) << i;
}

// Keyframe thinning through the command (the rule itself: test_loop_closure.cpp): on the
// clip, which hardly moves in 2.5 s, distance and angle 0 leave the time floor: kept keyframes
// are at least --loop-min-interval apart, fewer than the estimator made, and --loop-queries
// writes one row for each.
TEST(RunLoop, ThinnedKeyframesAreApartAndEveryQueryIsWritten) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("run_loop_thinning");
  const auto r = runCommand(runLine(clip, dir,
                                    "--loop-queries " + (dir / "queries.csv").string() +
                                        " --loop-min-distance 0 --loop-min-angle 0 --loop-min-interval 0.15"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("thinned out"), std::string::npos) << r.output;
  std::ifstream in(dir / "queries.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  ASSERT_EQ(line.rfind("query,query_t,queried,best,best_t,", 0), 0u) << line;
  std::vector<double> times;
  while (std::getline(in, line)) times.push_back(std::stod(line.substr(line.find(',') + 1)));
  ASSERT_GE(times.size(), 2u) << r.output;
  EXPECT_NE(r.output.find(fmt::format("loop closure: {} keyframes", times.size())), std::string::npos) << r.output;
  for (std::size_t k = 1; k < times.size(); ++k)
    EXPECT_GE(times[k] - times[k - 1], 0.15 - 1e-9) << "keyframes " << k - 1 << ", " << k;
}

}  // namespace
}  // namespace supervins::loop

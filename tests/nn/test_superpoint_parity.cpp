// SuperPoint in C++ against the PyTorch reference (training/supervins_models/superpoint.py) with
// random weights in the official superpoint_v1.pth layout, converted by
// training/convert_official.py. Tolerance: max relative error 1e-4 (the contract). fp32
// convolutions reorder the sums (blocked layouts, Winograd-free direct kernels), which costs a
// few ulps per layer, far below 1e-4. Relative errors use a floor of 1e-3 of the values' scale
// so that entries that are ~0 (descriptor components, probabilities of empty cells) do not turn
// rounding noise into huge ratios.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "nn_test_support.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/superpoint.h"
#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins::nn {
namespace {

struct CaseResult {
  double dense_scores = 0, dense_descriptors = 0, keypoints = 0, scores = 0, descriptors = 0;
  /// The engine's descriptors against PyTorch's dense map sampled at the engine's own keypoints.
  double descriptors_at_own_positions = 0;
  std::size_t expected_count = 0, actual_count = 0;
};

CaseResult runCase(const std::filesystem::path& dir, SuperPointConfig config) {
  const auto expected = SafetensorsFile::open(dir / "expected.safetensors");
  SuperPoint net(dir / "weights.safetensors", config);
  const cv::Mat image = cv::imread((dir / "image.png").string(), cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(image.empty());
  const Features f = net.detectAndDescribe(image);
  CaseResult r;
  const auto dense = expected.floats("dense_scores");
  const std::size_t pixels = static_cast<std::size_t>(image.rows) * image.cols;
  r.dense_scores =
      test::maxRelativeError({net.denseScores(), pixels}, dense, 1e-3 * *std::max_element(dense.begin(), dense.end()));
  const auto ddesc = expected.floats("dense_descriptors");
  const std::size_t cells = static_cast<std::size_t>(net.cellsHigh()) * net.cellsWide() * config.descriptor_dim;
  r.dense_descriptors = test::maxRelativeError({net.denseDescriptors(), cells}, ddesc, 1e-3);
  const auto kp = expected.floats("keypoints");
  const auto sc = expected.floats("scores");
  const auto de = expected.floats("descriptors");
  r.expected_count = sc.size();
  r.actual_count = f.size();
  if (r.expected_count != r.actual_count) return r;
  // Both lists in position order (row, then column): two keypoints whose scores agree to float
  // rounding may come out in either order of score, which is no disagreement about the keypoints.
  const std::size_t n = r.actual_count;
  const std::size_t dim = static_cast<std::size_t>(f.descriptor_dim);
  auto position_order = [n](auto x_of, auto y_of) {
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const long ya = std::lround(100.0 * y_of(a)), yb = std::lround(100.0 * y_of(b));
      return ya != yb ? ya < yb : std::lround(100.0 * x_of(a)) < std::lround(100.0 * x_of(b));
    });
    return order;
  };
  const auto actual_order = position_order([&](std::size_t i) { return f.keypoints[i].x(); },
                                           [&](std::size_t i) { return f.keypoints[i].y(); });
  const auto expected_order =
      position_order([&](std::size_t i) { return kp[2 * i]; }, [&](std::size_t i) { return kp[2 * i + 1]; });
  std::vector<float> kp_actual, kp_expected, sc_actual, sc_expected, de_actual, de_expected;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = actual_order[k], e = expected_order[k];
    kp_actual.insert(kp_actual.end(), {f.keypoints[a].x(), f.keypoints[a].y()});
    kp_expected.insert(kp_expected.end(), {kp[2 * e], kp[2 * e + 1]});
    sc_actual.push_back(f.scores[a]);
    sc_expected.push_back(sc[e]);
    de_actual.insert(de_actual.end(), f.descriptors.begin() + static_cast<std::ptrdiff_t>(a * dim),
                     f.descriptors.begin() + static_cast<std::ptrdiff_t>((a + 1) * dim));
    de_expected.insert(de_expected.end(), de.begin() + static_cast<std::ptrdiff_t>(e * dim),
                       de.begin() + static_cast<std::ptrdiff_t>((e + 1) * dim));
  }
  r.keypoints = test::maxRelativeError(kp_actual, kp_expected, 1.0);
  r.scores = test::maxRelativeError(sc_actual, sc_expected, 1e-3 * (sc.empty() ? 1.f : sc.front()));
  r.descriptors = test::maxRelativeError(de_actual, de_expected, 1e-3);
  std::vector<float> de_resampled(n * dim);
  sampleDenseDescriptors(ddesc.data(), net.cellsHigh(), net.cellsWide(), static_cast<int>(dim), image.cols, image.rows,
                         f.keypoints.data(), n, de_resampled.data());
  r.descriptors_at_own_positions = test::maxRelativeError(f.descriptors, de_resampled, 1e-3);
  std::printf(
      "max relative error: dense scores %.2e, dense descriptors %.2e, keypoints %.2e, scores %.2e, "
      "descriptors %.2e, descriptors at the engine's positions %.2e (%zu keypoints)\n",
      r.dense_scores, r.dense_descriptors, r.keypoints, r.scores, r.descriptors, r.descriptors_at_own_positions,
      r.actual_count);
  return r;
}

class SuperPointParity : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto reason = test::missingTorchReason()) GTEST_SKIP() << *reason;
  }
};

TEST_F(SuperPointParity, OfficialWidthsOddImageSizeMatchesPyTorch) {
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("superpoint", dir, "--height 101 --width 157 --seed 1");
  SuperPointConfig config;  // the official widths and post-processing defaults
  const auto r = runCase(dir, config);
  ASSERT_GT(r.expected_count, 50u) << "the case should have many keypoints";
  ASSERT_EQ(r.actual_count, r.expected_count);
  EXPECT_LE(r.dense_scores, 1e-4);
  EXPECT_LE(r.dense_descriptors, 1e-4);
  EXPECT_LE(r.keypoints, 1e-4);  // identical integer pixels
  EXPECT_LE(r.scores, 1e-4);
  EXPECT_LE(r.descriptors, 1e-4);
}

TEST_F(SuperPointParity, LightVariantWithTopKMatchesPyTorch) {
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("superpoint", dir,
                 "--height 96 --width 128 --widths 16,24,32,48,64 --dim 96 --max-keypoints 40 --nms-radius 3 "
                 "--remove-borders 6 --seed 2");
  SuperPointConfig config;
  config.widths = {16, 24, 32, 48, 64};
  config.descriptor_dim = 96;
  config.max_keypoints = 40;
  config.nms_radius = 3;
  config.remove_borders = 6;
  const auto r = runCase(dir, config);
  ASSERT_EQ(r.expected_count, 40u);
  ASSERT_EQ(r.actual_count, r.expected_count);
  EXPECT_LE(r.dense_scores, 1e-4);
  EXPECT_LE(r.keypoints, 1e-4);
  EXPECT_LE(r.scores, 1e-4);
  EXPECT_LE(r.descriptors, 1e-4);
}

// Sub-pixel refinement (issue 15): the same keypoint set, now at real-valued positions, and the
// descriptors sampled there. Positions are held to the same 1e-4 relative error (with a floor of
// 1 px): the quadratic fit is a closed form in double precision on both sides; cornerSubPix is the
// same OpenCV function on the same float image. The detector logits are spread less than in the
// other cases (gain 8, not 20): with random weights at gain 20 nearly every peak is a single
// pixel, whose quadratic fit is centred on it, and the case would not exercise the fit.
::testing::AssertionResult subpixelParity(const std::string& method, int window, const std::string& seed) {
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("superpoint", dir,
                 "--height 97 --width 131 --logit-gain 8 --subpixel " + method + " --subpixel-window " +
                     std::to_string(window) + " --seed " + seed);
  SuperPointConfig config;
  config.subpixel = parseSubpixelRefinement(method);
  config.subpixel_window = window;
  const auto r = runCase(dir, config);
  supervins::test::CheckList checks;
  checks.expect(r.expected_count > 50u, "the case has more than 50 keypoints");
  checks.expect(r.actual_count == r.expected_count, "the engine finds as many keypoints as PyTorch");
  if (r.actual_count != r.expected_count) return checks.result();
  checks.expect(r.keypoints <= 1e-4, "keypoints within 1e-4");
  checks.expect(r.scores <= 1e-4, "scores within 1e-4");
  // Descriptors: sampled where the engine put the keypoint, from the reference's dense map. Not
  // against PyTorch's descriptors directly: those are sampled at PyTorch's refined positions, and
  // the fit turns the dense scores' last-bit differences (oneDNN's and PyTorch's accumulation order,
  // ~4e-7, which differ between AVX2 and AVX-512 kernels) into position differences of ~1e-5
  // relative, which the descriptor map's slope turns into ~1e-4 (1.2e-4 measured on an AVX-512
  // host). The positions are held to 1e-4 above and the sampling at integer positions to PyTorch's
  // in the other cases, so together they check the same thing without compounding the two.
  checks.expect(r.descriptors_at_own_positions <= 1e-4, "descriptors within 1e-4 of the map sampled at the keypoints");
  // The case must exercise the refinement: positions off the integer grid.
  const auto kp = SafetensorsFile::open(dir / "expected.safetensors").floats("keypoints");
  const auto fractional =
      std::count_if(kp.begin(), kp.end(), [](float v) { return std::abs(v - std::round(v)) > 0.01f; });
  checks.expect(fractional > static_cast<std::ptrdiff_t>(kp.size() / 4), "more than a quarter refined coordinates");
  return checks.result();
}

TEST_F(SuperPointParity, QuadraticSubpixelRefinementMatchesPyTorch) {
  EXPECT_TRUE(subpixelParity("quadratic", 5, "5"));
}

TEST_F(SuperPointParity, CornerSubpixelRefinementMatchesPyTorch) {
  EXPECT_TRUE(subpixelParity("corner", 7, "6"));
}

TEST_F(SuperPointParity, Bf16ConvolutionsStayWithin1e2OfPyTorch) {
  // bf16 keeps 8 mantissa bits (relative rounding 2^-9 = 2e-3 per operand); the bound
  // for the bf16 path is 1e-2. Dense probabilities use the fp32 test's floor (1e-3 of the
  // largest); dense descriptor components a floor of a tenth of a typical unit-vector component
  // (0.1 / sqrt(D)), since bf16 rounding is relative to the operands, not to each tiny output.
  // Keypoints can move where two neighbouring scores are closer than the bf16 error, so the
  // sets are compared by overlap (positions in common) instead of identity.
  if (!bf16ConvolutionsSupported())
    GTEST_SKIP() << "this CPU has no bf16 convolution kernels: bf16 runs as fp32 (Bf16FallsBackToFp32...)";
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("superpoint", dir, "--height 120 --width 160 --seed 4");
  SuperPointConfig config;
  config.precision = Precision::kBf16;
  const auto expected = SafetensorsFile::open(dir / "expected.safetensors");
  SuperPoint net(dir / "weights.safetensors", config);
  const cv::Mat image = cv::imread((dir / "image.png").string(), cv::IMREAD_GRAYSCALE);
  const Features f = net.detectAndDescribe(image);
  const auto dense = expected.floats("dense_scores");
  const double score_error = test::maxRelativeError({net.denseScores(), dense.size()}, dense,
                                                    1e-3 * *std::max_element(dense.begin(), dense.end()));
  const auto ddesc = expected.floats("dense_descriptors");
  const double desc_error =
      test::maxRelativeError({net.denseDescriptors(), ddesc.size()}, ddesc, 0.1 / std::sqrt(256.0));
  const auto kp = expected.floats("keypoints");
  std::set<std::pair<float, float>> reference;
  for (std::size_t i = 0; i + 1 < kp.size(); i += 2) reference.insert({kp[i], kp[i + 1]});
  std::size_t common = 0;
  for (const auto& k : f.keypoints) common += reference.count({k.x(), k.y()});
  const double overlap = static_cast<double>(common) / static_cast<double>(std::max(reference.size(), f.size()));
  std::printf("bf16: max relative error dense scores %.2e, dense descriptors %.2e; keypoint overlap %.3f (%zu/%zu)\n",
              score_error, desc_error, overlap, common, reference.size());
  EXPECT_LE(score_error, 1e-2);
  EXPECT_LE(desc_error, 1e-2);
  EXPECT_GE(overlap, 0.95);
}

TEST_F(SuperPointParity, Bf16FallsBackToFp32WhereTheCpuHasNoBf16Kernels) {
  // Where the CPU has them, bf16 is what runs; where not, the same network runs in fp32 (the
  // shipped configs ask for bf16, and must work on any x86-64) and gives fp32's exact output.
  EXPECT_EQ(ConvGraph(Precision::kBf16).precision(), bf16ConvolutionsSupported() ? Precision::kBf16 : Precision::kFp32);
  EXPECT_EQ(ConvGraph(Precision::kFp32).precision(), Precision::kFp32);
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("superpoint", dir, "--height 64 --width 80 --seed 5");
  const cv::Mat image = cv::imread((dir / "image.png").string(), cv::IMREAD_GRAYSCALE);
  SuperPointConfig fp32, bf16;
  bf16.precision = Precision::kBf16;
  SuperPoint a(dir / "weights.safetensors", fp32), b(dir / "weights.safetensors", bf16);
  const Features fa = a.detectAndDescribe(image), fb = b.detectAndDescribe(image);
  ASSERT_GT(fa.size(), 0u);
  if (bf16ConvolutionsSupported()) {
    EXPECT_NE(std::vector<float>(a.denseScores(), a.denseScores() + 64 * 80),
              std::vector<float>(b.denseScores(), b.denseScores() + 64 * 80))
        << "bf16 kernels exist but the bf16 graph gave fp32's exact scores";
  } else {
    EXPECT_EQ(std::vector<float>(a.denseScores(), a.denseScores() + 64 * 80),
              std::vector<float>(b.denseScores(), b.denseScores() + 64 * 80));
    EXPECT_EQ(fa.size(), fb.size());
  }
}

TEST_F(SuperPointParity, WidthsAreReadFromTheWeights) {
  const auto dir = supervins::test::scratchDir("case");
  test::makeCase("superpoint", dir, "--height 64 --width 64 --widths 8,16,24,32,40 --dim 48 --seed 3");
  const auto config = SuperPointConfig::fromWeights(dir / "weights.safetensors");
  EXPECT_EQ(config.widths, (std::array<int, 5>{8, 16, 24, 32, 40}));
  EXPECT_EQ(config.descriptor_dim, 48);
}

// The keypoints moreKeypoints() adds from the last pass are the ones a larger budget would have
// returned: same positions, scores and descriptors, without running the network again (the
// learned front end hands them to loop closure).
TEST(SuperPointMoreKeypoints, AreWhatALargerBudgetReturns) {
  SUPERVINS_REQUIRE_SHARED(clip, "data/real/kimera_micro_euroc_V1_01");
  std::vector<std::filesystem::path> images;
  for (const auto& e : std::filesystem::directory_iterator(clip / "mav0/cam0/data")) images.push_back(e.path());
  ASSERT_FALSE(images.empty());
  std::sort(images.begin(), images.end());
  const cv::Mat image = cv::imread(images.front().string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  const auto weights = supervins::test::sourceDir() / "models/superpoint_supervins.safetensors";
  SuperPointConfig small = SuperPointConfig::fromWeights(weights), large = small;
  small.max_keypoints = 100;
  large.max_keypoints = 400;
  SuperPoint a(weights, small), b(weights, large);
  const Features fa = a.detectAndDescribe(image), fb = b.detectAndDescribe(image);
  ASSERT_EQ(fa.size(), 100u);
  ASSERT_GT(fb.size(), 300u);
  Features more;
  a.moreKeypoints(fa, 400, more);
  ASSERT_EQ(more.size(), fb.size());
  ASSERT_EQ(more.descriptors.size(), fb.descriptors.size());
  for (std::size_t i = 0; i < fb.size(); ++i) {
    ASSERT_EQ(more.keypoints[i], fb.keypoints[i]) << i;
    ASSERT_EQ(more.scores[i], fb.scores[i]) << i;
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < fb.descriptors.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(more.descriptors[i] - fb.descriptors[i])));
  EXPECT_LT(worst, 1e-6);
  // A budget below what the pass returned keeps what it returned.
  a.moreKeypoints(fa, 50, more);
  EXPECT_EQ(more.size(), fa.size());
}

}  // namespace
}  // namespace supervins::nn

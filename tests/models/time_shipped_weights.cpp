// Milliseconds per frame of the shipped weights (models/*.safetensors) through the C++ engine:
// the figures of models/MODEL_CARD.md and the "Learned weights" section of docs/benchmarks.md.
//
//   build/bin/time_shipped_weights [--frames 10] [--superpoint F] [--lightglue F]
//   (not a ctest: a measurement, seconds long; the weights default to models/)
//
// SuperPoint on real 752x480 EuRoC frames (V1_01 cam0 from ../shared, else a synthetic 752x480
// picture) at top-1024 and top-512, fp32 and bf16; LightGlue (the shipped defaults: adaptive
// depth and width) between consecutive frames, and at full depth for comparison. Each figure is
// the median over the frames after two warm-up calls (the first builds the graph and sizes the
// buffers), with the fastest in brackets: on a shared machine the fastest says what the code
// can do, the median what it did.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/nn/lightglue.h"
#include "supervins/nn/superpoint.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using supervins::nn::Features;
using supervins::nn::LightGlue;
using supervins::nn::LightGlueConfig;
using supervins::nn::MatchResult;
using supervins::nn::Precision;
using supervins::nn::SuperPoint;
using supervins::nn::SuperPointConfig;

struct Timing {
  double median_ms = 0;
  double fastest_ms = 0;
};

Timing summarise(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms.front()};
}

std::vector<cv::Mat> loadFrames(int count) {
  std::vector<cv::Mat> frames;
  if (const auto shared = supervins::test::sharedDir()) {
    const fs::path dir = *shared / "data/real/kimera_micro_euroc_V1_01/mav0/cam0/data";
    if (fs::is_directory(dir)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (std::size_t i = 20; i < files.size() && static_cast<int>(frames.size()) < count + 1; ++i)
        frames.push_back(cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE));
    }
  }
  if (frames.empty()) {
    std::fprintf(stderr, "../shared absent: timing on a synthetic 752x480 picture\n");
    cv::Mat img(480, 752, CV_8U);
    cv::randu(img, 0, 255);
    cv::GaussianBlur(img, img, cv::Size(0, 0), 2.0);
    for (int i = 0; i <= count; ++i) frames.push_back(img);
  }
  for (auto& f : frames) {
    if (f.cols != 752 || f.rows != 480) cv::resize(f, f, cv::Size(752, 480), 0, 0, cv::INTER_AREA);
  }
  return frames;
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void timeConfiguration(const fs::path& sp_path, const fs::path& lg_path, const std::vector<cv::Mat>& frames,
                       int max_keypoints, Precision precision) {
  auto spc = SuperPointConfig::fromWeights(sp_path);
  spc.max_keypoints = max_keypoints;
  spc.precision = precision;
  SuperPoint net(sp_path, spc);
  std::vector<Features> features(frames.size());
  for (int warm = 0; warm < 2; ++warm) net.detectAndDescribe(frames[0], features[0]);
  std::vector<double> sp_ms;
  std::size_t keypoints = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    net.detectAndDescribe(frames[i], features[i]);
    sp_ms.push_back(msSince(t0));
    keypoints += features[i].size();
  }
  const Timing sp = summarise(sp_ms);
  fmt::print("SuperPoint {} 752x480 top-{}: {:.1f} ms ({:.1f}), {:.0f} keypoints per frame\n",
             precision == Precision::kBf16 ? "bf16" : "fp32", max_keypoints, sp.median_ms, sp.fastest_ms,
             static_cast<double>(keypoints) / static_cast<double>(frames.size()));
  if (precision != Precision::kFp32) return;
  for (const bool adaptive : {true, false}) {
    auto lgc = LightGlueConfig::fromWeights(lg_path);
    if (!adaptive) {
      lgc.depth_confidence = -1;
      lgc.width_confidence = -1;
    }
    LightGlue glue(lg_path, lgc);
    MatchResult result;
    for (int warm = 0; warm < 2; ++warm) glue.match(features[0], features[1], result);
    std::vector<double> lg_ms;
    double matches = 0, layers = 0;
    for (std::size_t i = 0; i + 1 < frames.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      glue.match(features[i], features[i + 1], result);
      lg_ms.push_back(msSince(t0));
      matches += static_cast<double>(result.matches.size());
      layers += result.stop_layer;
    }
    const Timing lg = summarise(lg_ms);
    const double pairs = static_cast<double>(lg_ms.size());
    fmt::print("LightGlue {} top-{}: {:.1f} ms ({:.1f}), {:.0f} matches, {:.1f} layers per pair\n",
               adaptive ? "adaptive" : "full depth", max_keypoints, lg.median_ms, lg.fastest_ms, matches / pairs,
               layers / pairs);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 10;
  const fs::path models = supervins::test::sourceDir() / "models";
  fs::path sp = models / "superpoint_supervins.safetensors";
  fs::path lg = models / "lightglue_supervins.safetensors";
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc || (flag != "--frames" && flag != "--superpoint" && flag != "--lightglue")) {
      std::fprintf(stderr, "usage: time_shipped_weights [--frames N] [--superpoint F] [--lightglue F]\n");
      return 1;
    }
    if (flag == "--frames") frames = std::max(2, std::atoi(argv[i + 1]));
    if (flag == "--superpoint") sp = argv[i + 1];
    if (flag == "--lightglue") lg = argv[i + 1];
  }
  try {
    const auto images = loadFrames(frames);
    for (const int k : {1024, 512}) {
      timeConfiguration(sp, lg, images, k, Precision::kFp32);
      timeConfiguration(sp, lg, images, k, Precision::kBf16);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "time_shipped_weights: %s\n", e.what());
    return 1;
  }
  return 0;
}

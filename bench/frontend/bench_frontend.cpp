// The classical front end per frame at EuRoC's 752x480, mono and stereo: the steady state of
// a sequence (tracking, RANSAC, masking, top-up detection, stereo matching), one frame per
// iteration. On the real V1_01 clip when ../shared is there, otherwise on a synthetic texture
// panning across the view.

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <filesystem>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/retain_freed_memory.h"
#include "supervins/frontend/klt_feature_tracker.h"
#include "supervins/io/euroc_dataset.h"

namespace supervins {
namespace {

struct Sequence {
  std::vector<StereoImages> frames;
  TrackerCameras cameras;
  std::string source;
};

// Synthetic fallback: a smooth random texture, the view panning 3 px and the right camera
// seeing it 12 px shifted (a wall 4 m away, 11 cm baseline).
Sequence syntheticSequence(int count) {
  Sequence s;
  s.source = "synthetic texture";
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uniform(0.0F, 255.0F);
  cv::Mat noise(480 + 40, 752 + 3 * count + 40, CV_32FC1);
  for (int r = 0; r < noise.rows; ++r)
    for (int c = 0; c < noise.cols; ++c) noise.at<float>(r, c) = uniform(rng);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.5);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat texture;
  noise.convertTo(texture, CV_8UC1);
  CameraCalibration calibration;
  calibration.width = 752;
  calibration.height = 480;
  calibration.intrinsics = Eigen::Vector4d(458.654, 457.296, 367.215, 248.375);
  calibration.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  s.cameras.cam0 = camera::makeCameraModel(calibration);
  s.cameras.cam1 = camera::makeCameraModel(calibration);
  s.cameras.T_cam0_cam1.translation() = Eigen::Vector3d(0.11, 0.0, 0.0);
  for (int k = 0; k < count; ++k) {
    StereoImages f;
    f.t = k * 50'000'000LL;
    f.left = texture(cv::Rect(3 * k + 20, 20, 752, 480)).clone();
    f.right = texture(cv::Rect(3 * k + 32, 20, 752, 480)).clone();
    s.frames.push_back(f);
  }
  return s;
}

Sequence loadSequence() {
  const std::filesystem::path clip = std::filesystem::path(SUPERVINS_SHARED_DIR) / "data/real/kimera_micro_euroc_V1_01";
  std::error_code ec;
  if (!std::filesystem::exists(clip / "mav0", ec)) return syntheticSequence(95);
  const EurocDataset dataset(clip);
  Sequence s;
  s.source = "EuRoC V1_01 (95 frames)";
  s.cameras.cam0 = camera::makeCameraModel(dataset.cam0());
  s.cameras.cam1 = camera::makeCameraModel(*dataset.cam1());
  s.cameras.T_cam0_cam1 = dataset.cam0().T_B_S.inverse() * dataset.cam1()->T_B_S;
  for (const auto& ref : dataset.frames()) {
    if (!ref.right) continue;
    StereoImages f;
    f.t = ref.t;
    f.left = dataset.loadImage(ref.left, dataset.cam0());
    f.right = dataset.loadImage(*ref.right, *dataset.cam1());
    s.frames.push_back(f);
  }
  return s;
}

const Sequence& sequence() {
  static const Sequence s = loadSequence();  // loaded once for all benchmarks
  return s;
}

long minorPageFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// state.range(0): OpenCV threads (1 = the calling thread only, which is what CPU time then
// measures in full; 0 = OpenCV's default pool, where its workers' time is not in "CPU").
void runTracker(benchmark::State& state, bool stereo) {
  const int opencv_threads_before = cv::getNumThreads();
  cv::setNumThreads(static_cast<int>(state.range(0)) == 1 ? 1 : -1);
  const Sequence& s = sequence();
  TrackerCameras cameras = s.cameras;
  if (!stereo) cameras.cam1.reset();
  std::unique_ptr<KltFeatureTracker> tracker;
  std::size_t k = 0;
  TimestampNs t = 0;
  double features = 0;
  double matched = 0;
  double rejected = 0;
  std::size_t measured = 0;
  long faults = 0;
  for (auto _ : state) {
    if (!tracker) {
      state.PauseTiming();
      tracker = std::make_unique<KltFeatureTracker>(FrontendConfig{}, cameras);
      // Warm up: the first frame only detects; the benchmark measures the steady state.
      tracker->track({0, s.frames[0].left, stereo ? s.frames[0].right : cv::Mat()});
      k = 1;
      t = 0;
      state.ResumeTiming();
    }
    const StereoImages& f = s.frames[k];
    t += 50'000'000;  // monotonic across passes over the clip
    const long faults_before = minorPageFaults();
    const FeatureFrame out = tracker->track({t, f.left, stereo ? f.right : cv::Mat()});
    faults += minorPageFaults() - faults_before;
    benchmark::DoNotOptimize(out.observations.data());
    features += tracker->lastStats().tracked + tracker->lastStats().detected;
    matched += tracker->lastStats().stereo_matched;
    rejected += tracker->lastStats().stereo_rejected;
    ++measured;
    // Wrapping from the last frame to the first would be a jump no tracker sees in practice:
    // start a fresh tracker instead.
    if (++k == s.frames.size()) tracker.reset();
  }
  const double n = measured > 0 ? static_cast<double>(measured) : 1.0;
  state.counters["features"] = features / n;
  // Fresh pages cost ~13 us each here: the steady state should touch none.
  state.counters["page_faults"] = static_cast<double>(faults) / n;
  cv::setNumThreads(opencv_threads_before);
  if (stereo) {
    state.counters["stereo_matched"] = matched / n;
    state.counters["stereo_rejected"] = rejected / n;  // by the epipolar check, after KLT found them
  }
  state.SetLabel(s.source);
}

// glibc's default allocator settings against the product's (`supervins` calls
// retainFreedMemory() first thing). The setting cannot be undone inside a process, so the
// default-settings benchmarks are registered, and therefore run, first.
bool g_memory_retained = false;  // benchmark-process bookkeeping only

void runWithAllocatorSetting(benchmark::State& state, bool stereo, bool retain) {
  if (!retain && g_memory_retained) {
    state.SkipWithError("runs after retainFreedMemory(); run it alone or before the others");
    return;
  }
  if (retain && !g_memory_retained) g_memory_retained = retainFreedMemory();
  runTracker(state, stereo);
}

void BM_KltFrontendMonoGlibcDefault(benchmark::State& state) {
  runWithAllocatorSetting(state, false, false);
}
void BM_KltFrontendStereoGlibcDefault(benchmark::State& state) {
  runWithAllocatorSetting(state, true, false);
}
void BM_KltFrontendMono(benchmark::State& state) {
  runWithAllocatorSetting(state, false, true);
}
void BM_KltFrontendStereo(benchmark::State& state) {
  runWithAllocatorSetting(state, true, true);
}

BENCHMARK(BM_KltFrontendMonoGlibcDefault)
    ->ArgName("opencv_threads")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);
BENCHMARK(BM_KltFrontendStereoGlibcDefault)
    ->ArgName("opencv_threads")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);
BENCHMARK(BM_KltFrontendMono)->ArgName("opencv_threads")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_KltFrontendStereo)->ArgName("opencv_threads")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace
}  // namespace supervins

// The learned front end's per-frame cost, stage by stage, on consecutive frames of a simulated
// sequence (the real-time profile of issue 7): extraction, temporal LightGlue, KLT refinement,
// RANSAC, mask + re-detection, stereo extraction and stereo matching, plus the minor page faults
// per frame (fresh pages cost ~13 us each here) and the process CPU time (the CPU column).
//
// Each benchmark builds the tracker from the shipped config as `supervins run` does, decodes the
// frames first (not timed), then tracks them in order, one frame per iteration.
//
//   SUPERVINS_BENCH_SEQUENCE=/work/sim-suite/V101_normal SUPERVINS_BENCH_FRAMES=200
//     build/bin/bench_learned_frontend --benchmark_counters_tabular=true   (one command line)
//
// The sequence folder defaults to ../sim-suite/V101_normal next to the repository; the
// benchmarks are skipped when it is absent.

#include <sys/resource.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/retain_freed_memory.h"
#include "supervins/config/vins_config.h"
#include "supervins/frontend/learned_feature_tracker.h"
#include "supervins/io/euroc_dataset.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

fs::path sequenceDir() {
  if (const char* env = std::getenv("SUPERVINS_BENCH_SEQUENCE")) return env;
  return fs::path(SUPERVINS_SOURCE_DIR) / ".." / "sim-suite" / "V101_normal";
}

std::size_t frameCount() {
  if (const char* env = std::getenv("SUPERVINS_BENCH_FRAMES")) return static_cast<std::size_t>(std::atol(env));
  return 200;
}

long minorFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

struct Variant {
  bool stereo = false;
  std::string precision = "fp32";
  LearnedStereoMatcher stereo_matcher = LearnedStereoMatcher::kLightGlue;
  int max_keypoints = 0;  ///< learned_max_keypoints
};

void BM_LearnedFrontend(benchmark::State& state, const Variant& variant) {
  retainFreedMemory();  // as `supervins` does first thing
  const fs::path dir = sequenceDir();
  if (!fs::is_directory(dir / "mav0")) {
    state.SkipWithError(("no sequence at " + dir.string() + " (set SUPERVINS_BENCH_SEQUENCE)").c_str());
    return;
  }
  const EurocDataset dataset(dir);
  VinsConfigOptions options;
  options.num_cameras = variant.stereo ? 2 : 1;
  options.dataset.cam0 = dataset.cam0();
  options.dataset.cam1 = dataset.cam1();
  options.dataset.imu = dataset.imuCalibration();
  const fs::path config_path = fs::path(SUPERVINS_SOURCE_DIR) / "config" /
                               (variant.stereo ? "sim_stereo_imu_superpoint.yaml" : "sim_mono_imu_superpoint.yaml");
  VinsConfig config = readVinsConfig(config_path, options);
  config.frontend.learned.precision = variant.precision;
  config.frontend.learned.stereo_matcher = variant.stereo_matcher;
  config.frontend.learned.max_keypoints = variant.max_keypoints;

  TrackerCameras cameras;
  cameras.cam0 = camera::makeCameraModel(config.cameras[0]);
  if (variant.stereo) {
    cameras.cam1 = camera::makeCameraModel(config.cameras[1]);
    cameras.T_cam0_cam1 = config.estimator.T_body_cam[0].inverse() * config.estimator.T_body_cam[1];
  }
  const auto tracker = makeLearnedFeatureTracker("superpoint", config.frontend, cameras);
  const auto& learned = dynamic_cast<const LearnedFeatureTracker&>(*tracker);

  const std::size_t n = std::min(frameCount(), dataset.frames().size());
  std::vector<StereoImages> frames;
  frames.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const CameraFrameRef& f = dataset.frames()[i];
    StereoImages images;
    images.t = f.t;
    images.left = dataset.loadImage(f.left, dataset.cam0());
    if (variant.stereo && f.right) images.right = dataset.loadImage(*f.right, *dataset.cam1());
    frames.push_back(std::move(images));
  }

  double extract = 0, match = 0, refine = 0, ransac = 0, mask = 0, stereo_extract = 0, stereo = 0;
  double keypoints = 0, tracks = 0, stereo_matched = 0;
  // The first frames grow the buffers (networks, pyramids, track arrays) to their working size;
  // after them a frame should touch no fresh page.
  constexpr std::size_t kWarmFrames = 10;
  long faults = 0, steady_faults = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const long before = minorFaults();
    const FeatureFrame frame = tracker->track(frames[i % n]);
    const long frame_faults = minorFaults() - before;
    faults += frame_faults;
    if (i >= kWarmFrames) steady_faults += frame_faults;
    benchmark::DoNotOptimize(frame.observations.data());
    const LearnedTrackingStats& s = learned.lastLearnedStats();
    extract += s.extract_ms;
    match += s.match_ms;
    refine += s.refine_ms;
    ransac += s.ransac_ms;
    mask += s.mask_detect_ms;
    stereo_extract += s.stereo_extract_ms;
    stereo += s.stereo_ms;
    keypoints += s.keypoints;
    tracks += tracker->lastStats().tracked + tracker->lastStats().detected;
    stereo_matched += tracker->lastStats().stereo_matched;
    ++i;
  }
  const auto avg = [&state](double sum) { return benchmark::Counter(sum / static_cast<double>(state.iterations())); };
  state.counters["extract_ms"] = avg(extract);
  state.counters["lightglue_ms"] = avg(match);
  state.counters["klt_refine_ms"] = avg(refine);
  state.counters["ransac_ms"] = avg(ransac);
  state.counters["mask_detect_ms"] = avg(mask);
  state.counters["stereo_extract_ms"] = avg(stereo_extract);
  state.counters["stereo_match_ms"] = avg(stereo);
  state.counters["minflt"] = avg(static_cast<double>(faults));
  state.counters["minflt_steady"] =
      i > kWarmFrames ? static_cast<double>(steady_faults) / static_cast<double>(i - kWarmFrames) : 0.0;
  state.counters["keypoints"] = avg(keypoints);
  state.counters["tracks"] = avg(tracks);
  state.counters["stereo_matched"] = avg(stereo_matched);
}

// One frame per iteration, in order: the iteration count is the number of frames.
void frames(benchmark::internal::Benchmark* b) {
  b->Iterations(static_cast<benchmark::IterationCount>(frameCount()))
      ->Unit(benchmark::kMillisecond)
      ->MeasureProcessCPUTime()
      ->UseRealTime();
}

// Every variant names its keypoint budget, so that the rows stay what they say when the shipped
// config changes. The shipped default: mono_bf16_300 and stereo_klt_bf16_300; the previous one:
// mono_fp32_400 and stereo_lightglue_fp32_400.
BENCHMARK_CAPTURE(BM_LearnedFrontend, mono_fp32_400, Variant{false, "fp32", LearnedStereoMatcher::kLightGlue, 400})
    ->Apply(frames);
BENCHMARK_CAPTURE(BM_LearnedFrontend, mono_bf16_400, Variant{false, "bf16", LearnedStereoMatcher::kLightGlue, 400})
    ->Apply(frames);
BENCHMARK_CAPTURE(BM_LearnedFrontend, mono_bf16_300, Variant{false, "bf16", LearnedStereoMatcher::kLightGlue, 300})
    ->Apply(frames);
BENCHMARK_CAPTURE(BM_LearnedFrontend, stereo_lightglue_fp32_400,
                  Variant{true, "fp32", LearnedStereoMatcher::kLightGlue, 400})
    ->Apply(frames);
BENCHMARK_CAPTURE(BM_LearnedFrontend, stereo_klt_fp32_400, Variant{true, "fp32", LearnedStereoMatcher::kKlt, 400})
    ->Apply(frames);
BENCHMARK_CAPTURE(BM_LearnedFrontend, stereo_klt_bf16_400, Variant{true, "bf16", LearnedStereoMatcher::kKlt, 400})
    ->Apply(frames);
BENCHMARK_CAPTURE(BM_LearnedFrontend, stereo_klt_bf16_300, Variant{true, "bf16", LearnedStereoMatcher::kKlt, 300})
    ->Apply(frames);

}  // namespace
}  // namespace supervins

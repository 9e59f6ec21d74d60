// Estimator micro-benchmarks: IMU pre-integration per camera interval, and the per-frame back
// end (window solve + marginalisation) in steady state on the synthetic sequences the tests use.
//   ./build/bin/bench_estimator
// Counters: solve_ms / marg_ms are the estimator's own wall-clock timings averaged over the
// frames; the benchmark's CPU time is the per-frame total.

#include <benchmark/benchmark.h>

#include <memory>

#include "estimator/synthetic_vio.h"
#include "imu/synthetic_motion.h"
#include "supervins/estimator/sliding_window_estimator.h"
#include "supervins/imu/imu_preintegration.h"

namespace supervins {
namespace {

// One 20 Hz camera interval of 200 Hz IMU: reset + 10 midpoint steps with covariance.
void BM_PreintegrateCameraInterval(benchmark::State& state) {
  const test::SyntheticMotion motion;
  std::vector<ImuSample> samples;
  for (int k = 0; k <= 10; ++k) samples.push_back(motion.imu(k * 5'000'000LL));
  ImuPreintegration pre;
  for (auto _ : state) {
    pre.reset(ImuNoise{}, samples[0].accel, samples[0].gyro, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    for (int k = 1; k <= 10; ++k) pre.integrate(0.005, samples[k].accel, samples[k].gyro);
    benchmark::DoNotOptimize(pre.covariance().data());
  }
  state.SetItemsProcessed(state.iterations() * 10);
}
BENCHMARK(BM_PreintegrateCameraInterval);

// Re-propagating a 1 s window interval (200 samples), as after a large bias change.
void BM_RepropagateOneSecond(benchmark::State& state) {
  const test::SyntheticMotion motion;
  ImuPreintegration pre(ImuNoise{}, motion.accel(0.0), motion.gyro(0.0), Eigen::Vector3d::Zero(),
                        Eigen::Vector3d::Zero());
  for (int k = 1; k <= 200; ++k) pre.integrate(0.005, motion.accel(k * 0.005), motion.gyro(k * 0.005));
  double b = 0.0;
  for (auto _ : state) {
    b += 1e-3;
    pre.repropagate(Eigen::Vector3d::Constant(b), Eigen::Vector3d::Constant(0.1 * b));
    benchmark::DoNotOptimize(pre.delta().p.data());
  }
}
BENCHMARK(BM_RepropagateOneSecond);

// The back end per frame once tracking: pre-integration, triangulation, the window solve
// (VINS-Fusion settings: 10 keyframes, <= 8 iterations, DENSE_SCHUR) and marginalisation.
void runBackEnd(benchmark::State& state, bool stereo) {
  test::SyntheticVioOptions o;
  o.stereo = stereo;
  o.duration = 20.0;
  o.pixel_noise = 0.5;
  o.imu_noise = ImuNoise::fromDensities(2.0e-3, 1.7e-4, 3.0e-3, 2.0e-5, o.imu_rate);
  const test::SyntheticVio vio(o);
  EstimatorConfig config;
  config.num_cameras = stereo ? 2 : 1;
  config.T_body_cam = vio.T_body_cam;
  config.g_norm = vio.motion.g;
  config.report_window = false;

  std::unique_ptr<SlidingWindowEstimator> estimator;
  std::size_t frame = 0, imu = 0;
  EstimatorUpdate update;
  auto feed = [&]() {
    const FeatureFrame& f = vio.frames[frame++];
    while (imu < vio.imu.size() && vio.imu[imu].t <= f.t + kNsPerSecond / 20) estimator->addImu(vio.imu[imu++]);
    estimator->addFeatureFrame(f, update);
  };
  // Start (or restart) and run until tracking has settled (3 s after initialisation).
  auto start = [&]() {
    estimator = std::make_unique<SlidingWindowEstimator>(config);
    frame = imu = 0;
    int tracked = 0;
    while (tracked < 60 && frame < vio.frames.size()) {
      feed();
      if (update.status == EstimatorStatus::kTracking) ++tracked;
    }
  };
  start();
  double solve = 0.0, marg = 0.0;
  int frames = 0, landmarks = 0;
  for (auto _ : state) {
    if (frame == vio.frames.size()) {
      state.PauseTiming();
      start();
      state.ResumeTiming();
    }
    feed();
    solve += update.timings.optimisation_ms;
    marg += update.timings.marginalisation_ms;
    landmarks += update.num_tracked_landmarks;
    ++frames;
  }
  state.counters["solve_ms"] = solve / frames;
  state.counters["marg_ms"] = marg / frames;
  state.counters["landmarks"] = static_cast<double>(landmarks) / frames;
}

void BM_BackEndPerFrameMono(benchmark::State& state) {
  runBackEnd(state, false);
}
void BM_BackEndPerFrameStereo(benchmark::State& state) {
  runBackEnd(state, true);
}
BENCHMARK(BM_BackEndPerFrameMono)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(BM_BackEndPerFrameStereo)->Unit(benchmark::kMillisecond)->Iterations(300);

}  // namespace
}  // namespace supervins

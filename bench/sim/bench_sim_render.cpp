// Micro-benchmarks of the simulator's per-image costs on a full EuRoC-sized camera (752x480,
// radtan) in a Vicon-room scene with procedural textures: rendering one sub-frame, rendering
// a 10-sub-frame exposure, and developing the radiance into a noisy 8-bit image.
//   build/bin/bench_sim_render --benchmark_min_time=2

#include <benchmark/benchmark.h>

#include "supervins/camera/pinhole_radtan.h"
#include "supervins/sim/frame_renderer.h"
#include "supervins/sim/procedural_path.h"
#include "supervins/sim/scene_builder.h"
#include "supervins/sim/sim_config.h"

namespace supervins::sim {
namespace {

struct Fixture {
  Fixture() : textures(TextureLibrary::procedural(8, 512, 1)) {
    const Trajectory path = proceduralTrajectory(30.0, 0);
    std::vector<Eigen::Vector3d> points;
    for (std::size_t k = 0; k < path.size(); k += 10) points.push_back(path[k].p);
    scene = buildScene(SceneConfig{}, points, textures, 1);
    motion = std::make_unique<BodyMotion>(BodyMotion::fitTrajectory(path, 0.0, 25.0, 1.0, 0.1));
  }
  TextureLibrary textures;
  Scene scene;
  std::unique_ptr<BodyMotion> motion;
};

void renderExposure(benchmark::State& state) {
  const Fixture f;  // ~0.5 s to build, outside the timed loop
  ImagingConfig imaging;
  imaging.min_subframes = imaging.max_subframes = static_cast<int>(state.range(0));
  FrameRenderer renderer(RigConfig::eurocCam0(), 0, *f.motion, f.scene, f.textures, imaging, 1,
                         static_cast<int>(state.range(1)));
  std::uint64_t frame = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(renderer.render(1.0 + 0.05 * static_cast<double>(frame % 400), frame).data);
    ++frame;
  }
  state.counters["subframes/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * state.range(0)), benchmark::Counter::kIsRate);
}
BENCHMARK(renderExposure)->Args({1, 1})->Args({1, 2})->Args({10, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

void developImage(benchmark::State& state) {
  const Fixture f;  // ~0.5 s to build, outside the timed loop
  ImagingConfig imaging;
  imaging.illumination = state.range(0) == 0 ? 1.0 : 0.1;  // normal / dark (exact Poisson path)
  FrameRenderer renderer(RigConfig::eurocCam0(), 0, *f.motion, f.scene, f.textures, imaging, 1, 2);
  renderer.render(2.0, 0);
  const std::vector<float> radiance = renderer.radiance();
  cv::Mat image;
  std::vector<float> scratch;
  std::uint64_t index = 0;
  for (auto _ : state) {
    renderer.formation().develop(radiance, 1, index++, image, scratch);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(developImage)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace supervins::sim

// The README's default path end to end: `supervins run --frontend superpoint` (the shipped
// SuperPoint + LightGlue weights from models/) and `--frontend hybrid` on a short simulated
// stereo + IMU flight, scored against the exact ground truth and against KLT on the same
// images. A broken network, a wrong keypoint scale, a lost track or a front end that stops
// delivering makes its ATE leave the bound.
//
// Bounds: measured on this 10 s V1_01-motion flight (seed 7, --deterministic; 2-core AMD EPYC,
// fp32 networks), KLT 1.0 mm, superpoint 3.16x and hybrid 1.37x KLT (docs/benchmarks.md: the
// suite's normal cells are 1.16-2.34x for superpoint); with bf16 networks (AVX512-BF16 host) and
// superpoint's fallback threshold and stereo KLT continuation, superpoint 1.88x and hybrid 1.16x.
// The bounds (4x, 2x) hold both with a margin and fail on any gross error. About 2 CPU-minutes.

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/trajectory_io.h"
#include "support/test_support.h"

namespace supervins {
namespace {

struct RunOutcome {
  double ate_m = 0.0;
  std::size_t poses = 0;
  std::string final_status;
  int failures = -1;
  std::string output;
};

RunOutcome runAndScore(const std::filesystem::path& dataset, const std::filesystem::path& dir,
                       const std::string& frontend, const std::string& config) {
  const auto out = dir / (frontend + ".tum");
  const auto stats = dir / (frontend + ".json");
  const auto r = test::runCommand(
      fmt::format("{} run --dataset {} --config {} --frontend {} --deterministic --progress 0 --out {} --stats {}",
                  test::supervinsBinary().string(), dataset.string(), (test::sourceDir() / "config" / config).string(),
                  frontend, out.string(), stats.string()));
  RunOutcome o;
  o.output = r.output;
  EXPECT_EQ(r.exit_code, 0) << frontend << ":\n" << r.output;
  if (r.exit_code != 0) return o;
  const auto j = nlohmann::json::parse(test::readText(stats));
  o.final_status = j.at("final_status").get<std::string>();
  o.failures = j.at("failures").get<int>();
  const Trajectory estimate = readTum(out);
  o.poses = estimate.size();
  eval::EvaluationOptions options;
  options.alignment = eval::AlignmentKind::kPositionYaw;
  o.ate_m = eval::evaluateTrajectory(readEurocTrajectory(dataset / "mav0" / "state_groundtruth_estimate0" / "data.csv"),
                                     estimate, options)
                .ate_translation.rmse;
  return o;
}

TEST(LearnedFrontEndEndToEnd, SuperPointAndHybridStayWithinTheirBoundOfKltOnASimulatedFlight) {
  // The bounds below were measured on V1_01's motion; without ../shared the simulator would fly
  // its procedural path instead, where they do not hold (measured: superpoint 12x, hybrid 3.6x
  // KLT in a clone with no ../shared beside it), so the test needs the trajectory.
  SUPERVINS_REQUIRE_SHARED(motion, "data/real/openvins_euroc_groundtruth/V1_01_easy_original.txt");
  const auto dir = test::scratchDir("learned_e2e");
  const auto sim = test::runCommand(fmt::format("{} sim --preset normal --duration 10 --seed 7 --out {}",
                                                test::supervinsBinary().string(), (dir / "seq").string()));
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const RunOutcome klt = runAndScore(dir / "seq", dir, "klt", "sim_stereo_imu.yaml");
  const RunOutcome superpoint = runAndScore(dir / "seq", dir, "superpoint", "sim_stereo_imu_superpoint.yaml");
  const RunOutcome hybrid = runAndScore(dir / "seq", dir, "hybrid", "sim_stereo_imu_hybrid.yaml");
  std::cout << fmt::format("ATE posyaw: klt {:.4f} m, superpoint {:.4f} m ({:.2f}x), hybrid {:.4f} m ({:.2f}x)\n",
                           klt.ate_m, superpoint.ate_m, superpoint.ate_m / klt.ate_m, hybrid.ate_m,
                           hybrid.ate_m / klt.ate_m);
  ASSERT_GT(klt.poses, 150u) << klt.output;
  ASSERT_GT(klt.ate_m, 0.0);
  for (const auto* o : {&klt, &superpoint, &hybrid}) {
    // 201 frames: initialised within the first second and tracked to the end, never lost.
    EXPECT_GT(o->poses, 180u) << o->output;
    EXPECT_EQ(o->failures, 0) << o->output;
    EXPECT_EQ(o->final_status, "tracking") << o->output;
  }
  EXPECT_LT(superpoint.ate_m, 4.0 * klt.ate_m) << superpoint.output;
  EXPECT_LT(hybrid.ate_m, 2.0 * klt.ate_m) << hybrid.output;
}

}  // namespace
}  // namespace supervins

// The loop stage describing keyframes with the learned front end's own network output (issue 20,
// item 2): the ring that keeps each frame's features until its keyframe reaches the loop stage,
// and `supervins run` on the EuRoC V1_01 clip: with the learned front end no keyframe is
// extracted again and a true loop (the clip against its own map) is still accepted, a false one
// (another room, MH_05, against that map) is not; with KLT every keyframe is extracted as before.
// (The first keyframes after a monocular initialisation may still be extracted: the initialising
// window is spread over more frames than the ring keeps while no window is reported.)

#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "supervins/pipeline/frame_feature_ring.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;
using supervins::test::runCommand;

FrameFeatures frameAt(TimestampNs t, std::size_t keypoints = 300, std::size_t dense = 47 * 30 * 128) {
  FrameFeatures f;
  f.t = t;
  f.extractor = "superpoint-16-32-64-64-128";
  f.descriptor_dim = 128;
  f.keypoints.assign(keypoints, Eigen::Vector2f(1.f, 2.f));
  f.descriptors.assign(keypoints * 128, static_cast<float>(t));
  f.dense.assign(dense, 0.5f);
  f.cells_high = 30;
  f.cells_wide = 47;
  return f;
}

TEST(FrameFeatureRing, FindsFramesByTimeAndKeepsTheWindowAndWhatIsAhead) {
  FrameFeatureRing ring;
  for (TimestampNs t = 1; t <= 10; ++t) ring.put(frameAt(t * 100));
  ASSERT_EQ(ring.size(), 10u);
  ASSERT_NE(ring.find(300), nullptr);
  EXPECT_EQ(ring.find(300)->t, 300);
  EXPECT_EQ(ring.find(300)->descriptors.front(), 300.f);
  EXPECT_EQ(ring.find(350), nullptr);
  // The estimator's window holds 200, 500 and 700 (its newest); 800-1000 are the front end's lead.
  ring.retain({200, 500, 700}, 700);
  EXPECT_EQ(ring.size(), 6u);
  for (TimestampNs t : {200, 500, 700, 800, 900, 1000}) EXPECT_NE(ring.find(t), nullptr) << t;
  for (TimestampNs t : {100, 300, 400, 600}) EXPECT_EQ(ring.find(t), nullptr) << t;
  // A frame not after the newest is ignored (time order is the front end's).
  ring.put(frameAt(950));
  EXPECT_EQ(ring.find(950), nullptr);
  // While the estimator initialises (no window reported): the newest frames only.
  ring.retainNewest(2);
  EXPECT_EQ(ring.size(), 2u);
  EXPECT_NE(ring.find(900), nullptr);
  EXPECT_NE(ring.find(1000), nullptr);
  EXPECT_EQ(ring.find(800), nullptr);
}

TEST(FrameFeatureRing, ReusesItsSlotsOnceNobodyHoldsThemAndIsBounded) {
  FrameFeatureRing ring(4);
  for (TimestampNs t = 1; t <= 4; ++t) ring.put(frameAt(t));
  EXPECT_EQ(ring.slots(), 4u);
  // A frame handed to the loop stage stays valid while held, even after the ring let go of it.
  std::shared_ptr<const FrameFeatures> held = ring.find(2);
  ring.retain({}, 4);
  EXPECT_EQ(ring.size(), 0u);
  for (TimestampNs t = 5; t <= 7; ++t) ring.put(frameAt(t));
  EXPECT_EQ(ring.slots(), 4u) << "the three free slots are reused";
  ring.put(frameAt(8));
  EXPECT_EQ(ring.slots(), 5u) << "the held slot is not";
  ASSERT_NE(held, nullptr);
  EXPECT_EQ(held->t, 2);
  EXPECT_EQ(held->descriptors.front(), 2.f);
  // Steady state: put and retain as a run does, no new slot.
  held.reset();
  ring.retain({}, 8);
  const float* storage_before = nullptr;
  for (TimestampNs t = 9; t <= 40; ++t) {
    ring.put(frameAt(t));
    if (t == 9) storage_before = ring.find(9)->dense.data();
    ring.retain({t}, t);
  }
  EXPECT_EQ(ring.slots(), 5u);
  EXPECT_NE(storage_before, nullptr);
  // Never drained: the oldest goes at the capacity.
  FrameFeatureRing bounded(3);
  for (TimestampNs t = 1; t <= 5; ++t) bounded.put(frameAt(t));
  EXPECT_EQ(bounded.size(), 3u);
  EXPECT_EQ(bounded.evicted(), 2u);
  EXPECT_EQ(bounded.find(1), nullptr);
  EXPECT_NE(bounded.find(5), nullptr);
}

constexpr const char* kClip = "data/real/kimera_micro_euroc_V1_01";
constexpr const char* kOtherRoom = "data/real/euroc_MH05_clip_10s";

struct LoopRun {
  int exit_code = 0;
  std::string output;
  nlohmann::json loop;  ///< the stats JSON's "loop"
};

LoopRun runLoop(const fs::path& dataset, const fs::path& dir, const std::string& name, const std::string& frontend,
                const std::string& extra, const std::string& mode = "stereo", int frames = 50) {
  const std::string config =
      fmt::format("config/euroc_{}_imu{}.yaml", mode, frontend == "klt" ? "" : "_" + frontend);
  const fs::path stats = dir / (name + ".stats.json");
  // Every keyframe (no thinning): the clip moves too little in 2.5 s for the default thinning
  // to leave more than one or two.
  const std::string line = fmt::format(
      "{} run --dataset {} --config {} --frontend {} --progress 0 --deterministic --max-frames {} --out {} "
      "--out-loop {} --stats {} --loop-min-distance 0 --loop-min-angle 0 --loop-min-interval 0 {}",
      supervins::test::supervinsBinary().string(), dataset.string(), (supervins::test::sourceDir() / config).string(),
      frontend, frames, (dir / (name + ".vio.tum")).string(), (dir / (name + ".loop.tum")).string(), stats.string(), extra);
  const auto r = runCommand(line);
  LoopRun run{r.exit_code, r.output, {}};
  if (r.exit_code == 0 && fs::exists(stats)) run.loop = nlohmann::json::parse(supervins::test::readText(stats)).at("loop");
  return run;
}

// With the learned front end the loop stage runs no network of its own: every keyframe is
// described from the front end's features, and they still find the true loop (the same frames
// in a saved map) and refuse the false one (another room against that map).
TEST(LoopFrontendFeatures, TheLearnedFrontEndDescribesEveryKeyframeAndTheTrueLoopIsStillAccepted) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  SUPERVINS_REQUIRE_SHARED(other, kOtherRoom);
  const auto dir = supervins::test::scratchDir("loop_frontend_features");
  const fs::path map = dir / "clip.map";

  const std::string frontend = "";  // the default: --loop-describe frontend
  const LoopRun first = runLoop(clip, dir, "first", "superpoint", frontend + "--save-map " + map.string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_FALSE(first.loop.is_null()) << first.output;
  const auto keyframes = first.loop.at("keyframes").get<std::size_t>();
  ASSERT_GT(keyframes, 3u) << first.output;
  EXPECT_EQ(first.loop.at("extracted").get<std::size_t>(), 0u) << first.loop.dump();
  EXPECT_EQ(first.loop.at("described_from_frontend").get<std::size_t>(), keyframes) << first.loop.dump();
  EXPECT_EQ(first.loop.at("skipped").get<std::size_t>(), 0u);
  EXPECT_NE(first.output.find("no second extraction"), std::string::npos) << first.output;

  // The true loop: the same frames again, against the first run's map.
  const LoopRun second = runLoop(clip, dir, "second", "superpoint", frontend + "--load-map " + map.string());
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("relocalised in the map"), std::string::npos) << second.output;
  EXPECT_EQ(second.loop.at("extracted").get<std::size_t>(), 0u) << second.loop.dump();
  EXPECT_GT(second.loop.at("accepted").get<std::size_t>(), 0u) << second.loop.dump();
  EXPECT_NE(supervins::test::readText(dir / "second.loop.loops.csv").find("relocalisation"), std::string::npos);

  // The false loop: another room (MH_05's machine hall, cam0 only: a synthetic IMU from its
  // ground truth, mono) against the V1_01 map: its keyframes query the map, no loop is accepted.
  const fs::path other_imu = dir / "mh05";
  const auto added = runCommand(fmt::format("{} add-imu --dataset {} --out {} --overwrite",
                                            supervins::test::supervinsBinary().string(), other.string(),
                                            other_imu.string()));
  ASSERT_EQ(added.exit_code, 0) << added.output;
  const LoopRun third =
      runLoop(other_imu, dir, "third", "superpoint", frontend + "--load-map " + map.string(), "mono", 100);
  ASSERT_EQ(third.exit_code, 0) << third.output;
  EXPECT_GT(third.loop.at("keyframes").get<std::size_t>(), 3u) << third.output;
  EXPECT_GT(third.loop.at("described_from_frontend").get<std::size_t>(), 0u) << third.loop.dump();
  // Mono initialises over a window that spans more camera frames than it holds (keyframes are
  // rare while the parallax builds up); its frames' features are kept by the window's frame times
  // (EstimatorUpdate::window_times), so none of its keyframes is extracted either.
  EXPECT_EQ(third.loop.at("extracted").get<std::size_t>(), 0u) << third.loop.dump();
  EXPECT_NE(third.output.find("NOT relocalised"), std::string::npos) << third.output;
  EXPECT_EQ(third.loop.at("accepted").get<std::size_t>(), 0u) << third.loop.dump();
}

// KLT has no network: every keyframe is extracted, as before, even when the front end's features
// are asked for; and with the learned front end --loop-describe extractor brings the extraction back.
TEST(LoopFrontendFeatures, KltAndLoopDescribeExtractorExtractEveryKeyframe) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const auto dir = supervins::test::scratchDir("loop_frontend_features_klt");
  const LoopRun klt = runLoop(clip, dir, "klt", "klt", "--loop-describe frontend");
  ASSERT_EQ(klt.exit_code, 0) << klt.output;
  const auto keyframes = klt.loop.at("keyframes").get<std::size_t>();
  ASSERT_GT(keyframes, 3u) << klt.output;
  EXPECT_EQ(klt.loop.at("extracted").get<std::size_t>(), keyframes) << klt.loop.dump();
  EXPECT_EQ(klt.loop.at("described_from_frontend").get<std::size_t>(), 0u) << klt.loop.dump();

  const LoopRun forced = runLoop(clip, dir, "forced", "superpoint", "--loop-describe extractor");
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  const auto forced_keyframes = forced.loop.at("keyframes").get<std::size_t>();
  ASSERT_GT(forced_keyframes, 3u) << forced.output;
  EXPECT_EQ(forced.loop.at("extracted").get<std::size_t>(), forced_keyframes) << forced.loop.dump();
  EXPECT_EQ(forced.loop.at("described_from_frontend").get<std::size_t>(), 0u) << forced.loop.dump();
}

}  // namespace
}  // namespace supervins

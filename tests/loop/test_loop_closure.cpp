// The loop-closure stage end to end on a synthetic world: a body circling inside a textured
// cylinder twice, with a drifting VIO. Loops appear only where the place really repeats, the
// corrected trajectory is much closer to the truth, the asynchronous stage agrees with the
// synchronous one and never makes the caller wait, and a saved map lets a later run
// relocalise into it.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <numbers>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/loop/keyframe_thinning.h"
#include "supervins/loop/loop_closure.h"
#include "supervins/loop/map_file.h"
#include "supervins/loop/vocabulary_trainer.h"
#include "support/test_support.h"
#include "synthetic_descriptors.h"
#include "synthetic_scene.h"

namespace supervins::loop {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kDim = 64;
constexpr double kCircleRadius = 3.0;
constexpr double kLapSeconds = 60.0;
constexpr double kKeyframeSeconds = 0.5;

// One world, one vocabulary for all tests (trained on noisy views of the world's landmarks:
// users train their vocabulary for their environment).
struct World {
  synthetic::Scene scene;
  std::shared_ptr<const Vocabulary> vocabulary;
  World() {
    std::mt19937_64 rng(2024);
    scene = synthetic::cylinderScene(1500, 15.0, kDim, rng);
    TrainingSet set(synthetic::syntheticKind(kDim));
    for (int i = 0; i < 10; ++i) set.addImage(synthetic::perturbed(scene.descriptors, 0.05f, rng));
    VocabularyTrainingOptions options;
    options.branching = 10;
    options.levels = 3;
    vocabulary = std::make_shared<const Vocabulary>(trainVocabulary(set, options));
  }
};

const World& world() {
  static const World w;  // built once per test binary; const after construction
  return w;
}

// A run of keyframes from t0 to t1 along the circle, its VIO starting in frame `start` and
// drifting 0.05 deg/s in yaw and 1 cm/s in position.
struct CircleRun {
  std::vector<LoopKeyframeInput> keyframes;
  Trajectory truth, vio;
  CircleRun(double t0, double t1, std::uint64_t seed, const FourDofTransform& start = {}) {
    std::mt19937_64 rng(seed);
    synthetic::ObservationNoise noise;
    for (double t = t0; t <= t1 + 1e-9; t += kKeyframeSeconds) {
      const Eigen::Isometry3d T_true = synthetic::circlePose(kCircleRadius, 2.0 * kPi * t / kLapSeconds);
      const Eigen::Isometry3d T_vio = start.apply(
          synthetic::driftAt(t - t0, 0.05 * kPi / 180.0, Eigen::Vector3d(0.01, -0.005, 0.002)).apply(T_true));
      const auto stamp = static_cast<TimestampNs>(std::llround(t * 1e9));
      keyframes.push_back(synthetic::observe(world().scene, stamp, T_true, T_vio, {}, noise, rng));
      truth.push_back(stamped(stamp, T_true));
      vio.push_back(stamped(stamp, T_vio));
    }
  }
  static StampedPose stamped(TimestampNs t, const Eigen::Isometry3d& T) {
    StampedPose p;
    p.t = t;
    p.p = T.translation();
    p.q = Eigen::Quaterniond(T.linear());
    return p;
  }
};

LoopClosureConfig configFor(bool asynchronous) {
  LoopClosureConfig config;
  config.asynchronous = asynchronous;
  config.verifier.focal_length_px = synthetic::CameraModel{}.focal_px;
  return config;
}

// Every event must be a true revisit: the measured relative pose close to the true one.
void expectTrueLoops(const std::vector<LoopEvent>& events, const Trajectory& truth) {
  for (const LoopEvent& e : events) {
    const Eigen::Isometry3d T_true = truth[e.candidate].isometry().inverse() * truth[e.query].isometry();
    const Eigen::Isometry3d error = T_true.inverse() * e.T_candidate_query;
    // A loop to the wrong place would be metres off. PnP on 25+ points 12-15 m away with 2 cm
    // point noise is good to a few cm, up to ~0.1 m along the viewing direction when few
    // points are shared (the first loops of a revisit): 0.25 m and 1.5 deg leave room.
    EXPECT_LT(error.translation().norm(), 0.25) << "loop " << e.query << " -> " << e.candidate;
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle(), 1.5 * kPi / 180.0)
        << "loop " << e.query << " -> " << e.candidate;
  }
}

TEST(LoopClosure, TwoLapsCloseLoopsAndCorrectTheDrift) {
  const CircleRun run(0.0, 2 * kLapSeconds, 1);
  LoopClosure loop(world().vocabulary, configFor(false));
  for (const auto& kf : run.keyframes) loop.addKeyframe(kf);
  loop.flush();
  const std::vector<LoopEvent> events = loop.events();
  const LoopClosureStats stats = loop.stats();
  EXPECT_EQ(stats.keyframes, run.keyframes.size());
  // The place repeats from the end of the first lap on; most keyframes of the second lap
  // should close a loop (they see the same wall as a keyframe of the first lap).
  EXPECT_GT(events.size(), run.keyframes.size() / 4) << stats.candidates << " candidates";
  expectTrueLoops(events, run.truth);
  for (const LoopEvent& e : events) {
    EXPECT_EQ(e.kind, LoopEvent::Kind::kLoop);
    EXPECT_GE(e.inliers, 25);
    EXPECT_GE(toSeconds(e.query_t - e.candidate_t), 20.0) << "recent keyframes are excluded";
  }
  const double raw = synthetic::positionRmse(run.vio, run.truth);
  const double corrected = synthetic::positionRmse(loop.keyframeTrajectory(), run.truth);
  // The VIO ends ~1.3 m off. The issue asks for <= 0.6x with loop closure on a real run;
  // with loops this clean the pose graph must do far better than that.
  std::printf("[   info   ] raw VIO %.3f m, loop-corrected %.3f m (position RMSE), %zu loops\n", raw, corrected,
              events.size());
  EXPECT_GT(raw, 0.5);
  EXPECT_LT(corrected, 0.25 * raw) << "raw " << raw << " corrected " << corrected;
  // The correction for VIO poses maps the last VIO pose onto the last corrected keyframe.
  const Eigen::Isometry3d last = loop.correct(run.vio.back().isometry());
  EXPECT_LT((last.translation() - loop.keyframeTrajectory().back().p).norm(), 1e-6);
}

// The keyframes' int8 descriptors (the default) close the loops that float ones close, with a
// quarter of the descriptor memory (issue 17, item 7).
TEST(LoopClosure, Int8DescriptorsCloseTheLoopsOfFloatOnesInAQuarterOfTheMemory) {
  const CircleRun run(0.0, 2 * kLapSeconds, 1);
  struct Outcome {
    std::size_t loops = 0;
    double corrected = 0.0;
    std::size_t bytes = 0;
  };
  const auto runWith = [&](DescriptorStorage storage) {
    LoopClosureConfig config = configFor(false);
    config.descriptor_storage = storage;
    LoopClosure loop(world().vocabulary, config);
    for (const auto& kf : run.keyframes) loop.addKeyframe(kf);
    loop.flush();
    expectTrueLoops(loop.events(), run.truth);
    return Outcome{loop.events().size(), synthetic::positionRmse(loop.keyframeTrajectory(), run.truth),
                   loop.stats().keyframe_bytes};
  };
  const Outcome f = runWith(DescriptorStorage::kFloat);
  const Outcome q = runWith(DescriptorStorage::kInt8);
  std::printf("[   info   ] float: %zu loops, %.3f m, %zu keyframe bytes; int8: %zu loops, %.3f m, %zu bytes\n", f.loops,
              f.corrected, f.bytes, q.loops, q.corrected, q.bytes);
  EXPECT_GE(static_cast<double>(q.loops), 0.95 * static_cast<double>(f.loops));
  EXPECT_LT(q.corrected, 1.1 * f.corrected + 0.005);
  EXPECT_LT(static_cast<double>(q.bytes), 0.5 * static_cast<double>(f.bytes)) << "descriptors dominate a keyframe";
}

TEST(LoopClosure, NoRevisitNoLoop) {
  // Half a lap: keyframes older than the 20 s window look at walls 120 deg away.
  const CircleRun run(0.0, 0.5 * kLapSeconds, 2);
  LoopClosure loop(world().vocabulary, configFor(false));
  for (const auto& kf : run.keyframes) loop.addKeyframe(kf);
  EXPECT_TRUE(loop.events().empty());
  EXPECT_EQ(loop.stats().accepted, 0u);
  // Without a loop the correction is the identity.
  EXPECT_TRUE(loop.correct(run.vio.back().isometry()).isApprox(run.vio.back().isometry(), 1e-12));
}

// The same kind of texture somewhere else: scene A's landmarks turned half a circle about the
// cylinder's axis, their descriptors shuffled among neighbours (groups of 40 consecutive in
// azimuth, ~10 deg of wall). A view of it holds nearly the bag of words of the matching view of A
// (same words, same counts), but arranged differently: bag of words alone would call it A.
synthetic::Scene similarTextureElsewhere(const synthetic::Scene& a, std::mt19937_64& rng) {
  std::vector<int> order(a.landmarks.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  const auto azimuth = [&](int i) { return std::atan2(a.landmarks[i].y(), a.landmarks[i].x()); };
  std::sort(order.begin(), order.end(), [&](int x, int y) { return azimuth(x) < azimuth(y); });
  synthetic::Scene b = a;
  const Eigen::Matrix3d half_turn = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& p : b.landmarks) p = half_turn * p;
  constexpr std::size_t kGroup = 40;
  for (std::size_t start = 0; start < order.size(); start += kGroup) {
    const std::size_t end = std::min(order.size(), start + kGroup);
    std::vector<int> shuffled(order.begin() + static_cast<std::ptrdiff_t>(start),
                              order.begin() + static_cast<std::ptrdiff_t>(end));
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    for (std::size_t k = start; k < end; ++k) b.descriptors.row(order[k]) = a.descriptors.row(shuffled[k - start]);
  }
  return b;
}

TEST(LoopClosure, ATrueRevisitIsAcceptedAndASimilarlyTexturedOtherPlaceIsRefused) {
  // A short flight that revisits: place A (t = 0-8 s), then the similar texture on the far side
  // of the cylinder (30-38 s: A's keyframes are old enough to be candidates), then A again
  // (60-68 s). Keyframes every 0.5 s, the body turning 0.5 deg per keyframe, VIO drifting.
  std::mt19937_64 rng(77);
  const synthetic::Scene& scene_a = world().scene;
  const synthetic::Scene scene_b = similarTextureElsewhere(scene_a, rng);
  synthetic::ObservationNoise noise;
  struct Segment {
    double t0;
    const synthetic::Scene* scene;
    double angle0;
  };
  const Segment segments[] = {{0.0, &scene_a, 0.0}, {30.0, &scene_b, kPi}, {60.0, &scene_a, 0.0}};
  LoopClosureConfig config = configFor(false);
  config.record_queries = true;
  LoopClosure loop(world().vocabulary, config);
  Trajectory truth;
  std::vector<int> segment_of;
  for (int s = 0; s < 3; ++s) {
    for (int k = 0; k <= 16; ++k) {
      const double t = segments[s].t0 + 0.5 * k;
      const Eigen::Isometry3d T_true =
          synthetic::circlePose(kCircleRadius, segments[s].angle0 + k * 0.5 * kPi / 180.0);
      const Eigen::Isometry3d T_vio =
          synthetic::driftAt(t, 0.05 * kPi / 180.0, Eigen::Vector3d(0.01, -0.005, 0.002)).apply(T_true);
      const auto stamp = static_cast<TimestampNs>(std::llround(t * 1e9));
      loop.addKeyframe(synthetic::observe(*segments[s].scene, stamp, T_true, T_vio, {}, noise, rng));
      truth.push_back(CircleRun::stamped(stamp, T_true));
      segment_of.push_back(s);
    }
  }
  loop.flush();
  const std::vector<LoopEvent> events = loop.events();
  const std::vector<LoopQueryRecord> records = loop.queryRecords();
  ASSERT_EQ(records.size(), truth.size());

  // The true revisit: A's second pass closes loops with its first pass, and only with it.
  std::size_t true_loops = 0;
  for (const LoopEvent& e : events) {
    EXPECT_EQ(segment_of[e.query], 2) << "loop " << e.query << " -> " << e.candidate << ": the query is not A again";
    EXPECT_EQ(segment_of[e.candidate], 0) << "loop " << e.query << " -> " << e.candidate << ": not to A's first pass";
    if (segment_of[e.query] == 2 && segment_of[e.candidate] == 0) ++true_loops;
  }
  EXPECT_GE(true_loops, 3u) << loop.stats().candidates << " candidates";
  expectTrueLoops(events, truth);

  // The false one: the similar texture's keyframes found A by bag of words, verification was
  // asked, and refused it (so the refusal is verification's doing, not the detector's).
  std::size_t refused_on_b = 0;
  for (const LoopQueryRecord& r : records) {
    if (segment_of[r.query] != 1) continue;
    EXPECT_NE(r.outcome, LoopQueryRecord::Outcome::kAccepted) << "keyframe " << r.query;
    if (r.outcome == LoopQueryRecord::Outcome::kRejected && r.detection.has_winner &&
        segment_of[r.detection.keyframe] == 0)
      ++refused_on_b;
  }
  EXPECT_GE(refused_on_b, 3u) << "the similar texture never reached verification: the test shows nothing";
}

StampedPose poseAt(double t, const Eigen::Vector3d& p, double yaw_deg) {
  StampedPose pose;
  pose.t = static_cast<TimestampNs>(std::llround(t * 1e9));
  pose.p = p;
  pose.q = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * kPi / 180.0, Eigen::Vector3d::UnitZ()));
  return pose;
}

TEST(KeyframeThinning, KeepsAKeyframeOnlyAfterTheIntervalAndWhenMovedOrTurned) {
  KeyframeThinningConfig config;
  config.min_distance_m = 0.2;
  config.min_angle_deg = 10.0;
  config.min_interval_s = 0.25;
  KeyframeThinning thinning(config);
  EXPECT_TRUE(thinning.keep(poseAt(0.0, {0, 0, 0}, 0)));        // the first
  EXPECT_FALSE(thinning.keep(poseAt(0.1, {1, 0, 0}, 0)));       // far, but too soon
  EXPECT_FALSE(thinning.keep(poseAt(0.3, {0.15, 0, 0}, 5)));    // late enough, not moved enough
  EXPECT_TRUE(thinning.keep(poseAt(0.35, {0.21, 0, 0}, 0)));    // moved 0.21 m
  EXPECT_FALSE(thinning.keep(poseAt(0.7, {0.3, 0, 0}, 9)));     // 0.09 m and 9 deg from the last kept
  EXPECT_TRUE(thinning.keep(poseAt(0.8, {0.3, 0, 0}, 11)));     // turned 11 deg
  // Hovering for a minute adds nothing.
  int kept = 0;
  for (int k = 1; k <= 600; ++k) kept += thinning.keep(poseAt(0.8 + 0.1 * k, {0.3, 0.01 * (k % 2), 0}, 11)) ? 1 : 0;
  EXPECT_EQ(kept, 0);
  // All zero: every keyframe (the time stamps still increase).
  KeyframeThinning every(KeyframeThinningConfig{0.0, 0.0, 0.0});
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(every.keep(poseAt(0.01 * k, {0, 0, 0}, 0))) << k;
  KeyframeThinningConfig bad;
  bad.min_angle_deg = -1.0;
  EXPECT_THROW(KeyframeThinning{bad}, ConfigError);
}

// CPU time of the calling thread: unlike wall time, not stretched while the thread waits.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

TEST(LoopClosure, AsynchronousAgreesWithSynchronousAndNeverBlocksTheCaller) {
  const CircleRun run(0.0, 2 * kLapSeconds, 3);
  LoopClosure sync(world().vocabulary, configFor(false));
  const double sync_cpu_start = threadCpuSeconds();
  for (const auto& kf : run.keyframes) sync.addKeyframe(kf);
  const double sync_cpu_s = threadCpuSeconds() - sync_cpu_start;  // detection + optimisation inline

  LoopClosureConfig config = configFor(true);
  config.queue_capacity = run.keyframes.size();  // the whole run fits: adding never waits
  LoopClosure async(world().vocabulary, config);
  // A reader in another thread, as the VIO thread would use the stage.
  std::atomic<bool> done{false};
  std::atomic<std::size_t> reads{0};
  std::thread reader([&] {
    std::size_t last_events = 0;
    while (!done) {
      const FourDofTransform c = async.correction();
      EXPECT_TRUE(std::isfinite(c.yaw) && c.translation.allFinite());
      const std::size_t n = async.events().size();
      EXPECT_GE(n, last_events);  // events are only ever appended
      last_events = n;
      EXPECT_LE(async.keyframeTrajectory().size(), run.keyframes.size());
      ++reads;
    }
  });
  const double adding_cpu_start = threadCpuSeconds();
  for (const auto& kf : run.keyframes) async.addKeyframe(kf);
  const double adding_cpu_s = threadCpuSeconds() - adding_cpu_start;
  async.flush();
  done = true;
  reader.join();
  EXPECT_GT(reads.load(), 0u);
  // Handing a keyframe over is a copy; detection and optimisation happen behind it. The calling
  // thread's own CPU time is compared (not wall time, which a loaded 2-core machine stretches
  // at random): the synchronous stage spends all of the work on the caller's thread.
  EXPECT_LT(adding_cpu_s, 0.2 * sync_cpu_s)
      << "adding cost the caller " << adding_cpu_s << " s of CPU; the synchronous stage " << sync_cpu_s << " s";

  const auto a = async.events();
  const auto s = sync.events();
  ASSERT_EQ(a.size(), s.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].query, s[i].query);
    EXPECT_EQ(a[i].candidate, s[i].candidate);
  }
  // The optimiser ran on other snapshots, so the last solution may differ in the last digits
  // of convergence, not more.
  const Trajectory ta = async.keyframeTrajectory();
  const Trajectory ts = sync.keyframeTrajectory();
  ASSERT_EQ(ta.size(), ts.size());
  EXPECT_LT(synthetic::positionRmse(ta, ts), 0.01);
  EXPECT_GE(async.stats().optimisations, 1u);
}

// The pose-graph thread keeps to its CPU budget (optimisation_core_share): with a share so small
// that the first solve (a few ms) earns a pause of many seconds, the loops found after it wait,
// all of them, for one more optimisation; flush() does not wait out the pause, and its result is
// the synchronous stage's.
TEST(LoopClosure, ThePoseGraphThreadKeepsToItsCpuBudgetAndFlushDoesNotWait) {
  const CircleRun run(0.0, 2 * kLapSeconds, 3);
  LoopClosure sync(world().vocabulary, configFor(false));
  for (const auto& kf : run.keyframes) sync.addKeyframe(kf);

  LoopClosureConfig config = configFor(true);
  config.queue_capacity = run.keyframes.size();
  config.optimisation_core_share = 1e-4;  // 3 ms of solving -> 30 s of pause
  LoopClosure async(world().vocabulary, config);
  for (const auto& kf : run.keyframes) async.addKeyframe(kf);
  // Until the last keyframe's detection is done (it joins the graph before its query).
  while (async.stats().keyframes < run.keyframes.size()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const LoopClosureStats before = async.stats();
  EXPECT_GT(before.accepted, 10u);
  EXPECT_LE(before.optimisations, 1u) << "the budget allows one solve and then a long pause";
  const auto flush_start = std::chrono::steady_clock::now();
  async.flush();
  const double flush_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - flush_start).count();
  EXPECT_LT(flush_s, 5.0) << "flush waited out the budget's pause";
  const LoopClosureStats after = async.stats();
  EXPECT_EQ(after.optimisations, before.optimisations + 1) << "every loop since went into one solve";
  EXPECT_GT(after.optimisation_cpu_ms_total, 0.0);
  EXPECT_EQ(async.events().size(), sync.events().size());
  EXPECT_LT(synthetic::positionRmse(async.keyframeTrajectory(), sync.keyframeTrajectory()), 0.01);

  config.optimisation_core_share = 0.0;
  EXPECT_THROW(LoopClosure(world().vocabulary, config), std::invalid_argument);
  config.optimisation_core_share = 1.5;
  EXPECT_THROW(LoopClosure(world().vocabulary, config), std::invalid_argument);
}

TEST(LoopClosure, ASavedMapRelocalisesALaterRun) {
  const auto dir = supervins::test::scratchDir("map");
  const CircleRun first(0.0, kLapSeconds, 4);
  {
    LoopClosure loop(world().vocabulary, configFor(false));
    for (const auto& kf : first.keyframes) loop.addKeyframe(kf);
    loop.saveMap(dir / "map.bin");
  }
  // A later run over the same place: its VIO starts somewhere else, turned by 40 deg.
  FourDofTransform start;
  start.yaw = 40.0 * kPi / 180.0;
  start.translation = Eigen::Vector3d(5.0, -3.0, 0.5);
  const CircleRun later(100.0, 100.0 + 0.5 * kLapSeconds, 5, start);
  LoopClosure loop(world().vocabulary, configFor(false));
  loop.loadMap(dir / "map.bin");
  EXPECT_EQ(loop.stats().map_keyframes, first.keyframes.size());
  EXPECT_FALSE(loop.relocalised());
  for (const auto& kf : later.keyframes) loop.addKeyframe(kf);
  ASSERT_TRUE(loop.relocalised());
  const auto events = loop.events();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, LoopEvent::Kind::kRelocalisation);
  EXPECT_EQ(events.front().candidate_session, 0);
  // After relocalisation the run lives in the map's frame, which is the first run's VIO
  // frame (with its loop corrections): close to the truth, unlike the run's own VIO.
  const Trajectory corrected = loop.keyframeTrajectory();
  ASSERT_EQ(corrected.size(), later.truth.size());
  const std::size_t first_relocalised = events.front().query - first.keyframes.size();
  Trajectory tail(corrected.begin() + static_cast<std::ptrdiff_t>(first_relocalised), corrected.end());
  Trajectory tail_truth(later.truth.begin() + static_cast<std::ptrdiff_t>(first_relocalised), later.truth.end());
  EXPECT_LT(synthetic::positionRmse(tail, tail_truth), 0.15);
  EXPECT_GT(synthetic::positionRmse(later.vio, later.truth), 5.0);
}

TEST(LoopClosure, MapsOfAnotherExtractorOrBrokenFilesAreRefused) {
  const auto dir = supervins::test::scratchDir("map");
  const CircleRun run(0.0, 10.0, 6);
  {
    LoopClosure loop(world().vocabulary, configFor(false));
    for (const auto& kf : run.keyframes) loop.addKeyframe(kf);
    loop.saveMap(dir / "map.bin");
  }
  // Another extractor: a vocabulary for 32-d descriptors.
  std::mt19937_64 rng(1);
  TrainingSet set(DescriptorKind{"xfeat", 32});
  set.addImage(synthetic::randomDescriptors(200, 32, rng));
  VocabularyTrainingOptions options;
  options.levels = 2;
  auto other = std::make_shared<const Vocabulary>(trainVocabulary(set, options));
  LoopClosure loop(other, configFor(false));
  try {
    loop.loadMap(dir / "map.bin");
    FAIL() << "a map of another extractor was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("made with synthetic (64-d) descriptors, but this run uses xfeat (32-d)"),
              std::string::npos)
        << e.what();
  }
  // Truncated and corrupted files.
  const std::string bytes = supervins::test::readText(dir / "map.bin");
  supervins::test::writeText(dir / "cut.bin", bytes.substr(0, bytes.size() / 2));
  LoopClosure again(world().vocabulary, configFor(false));
  try {
    again.loadMap(dir / "cut.bin");
    FAIL() << "a truncated map was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated map file"), std::string::npos) << e.what();
  }
  std::string flipped = bytes;
  flipped[bytes.size() / 3] = static_cast<char>(flipped[bytes.size() / 3] ^ 1);
  supervins::test::writeText(dir / "flipped.bin", flipped);
  EXPECT_THROW(again.loadMap(dir / "flipped.bin"), InputError);
  // A good map loads.
  EXPECT_NO_THROW(again.loadMap(dir / "map.bin"));
}

// A map file whose bag of words claims 2^32 - 256 entries (found by fuzz/fuzz_binary_files):
// refused by the count check before anything is allocated for it, not a 34 GB allocation.
TEST(LoopClosure, AGarbledWordCountIsRefusedBeforeAllocating) {
  const auto dir = supervins::test::scratchDir("map_word_count");
  static const char kBytes[] =
      "\x53\x56\x49\x4e\x53\x4d\x41\x50\x01\x00\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x00\x00\x00"
      "\xbe\xa9\x7e\xc7\xfc\x7f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\xa8\x00\x00\x7f\xfc\xc7"
      "\x7e\xa7\x72\x00\x00\x00\x00\x00\x00\x00\x7b\x22\x32\x5f\x5f\x6d\x65\x74\x61\x64\x61\x74\x61\x5f"
      "\x5f\x22\x3a\x20\x3b\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
      "\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
      "\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
      "\x00\x00\x00\x00\x00\x00\x00\x00\x00\xff\xff\xff\xff\xff\xff\xff\x22\x3a\x20\x22\x70\x74\x22\x7d"
      "\x2c\x20\x22\x61\x22\x3a\x20\x7b\x22\x64\x74\x79\xff\x3a\x20\xff\xff\xff\xff\xff\xff\x22\x49";
  supervins::test::writeText(dir / "garbled.map", std::string(kBytes, sizeof(kBytes) - 1));
  try {
    (void)readMap(dir / "garbled.map");
    FAIL() << "a garbled map was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("garbled map file"), std::string::npos) << e.what();
  }
}

TEST(LoopClosure, AMapIndexedByAnotherVocabularyIsReindexed) {
  const auto dir = supervins::test::scratchDir("map");
  const CircleRun first(0.0, kLapSeconds, 7);
  {
    LoopClosure loop(world().vocabulary, configFor(false));
    for (const auto& kf : first.keyframes) loop.addKeyframe(kf);
    loop.saveMap(dir / "map.bin");
  }
  // Same descriptor kind, another vocabulary (another seed): the map's bags of words are
  // meaningless to it, so they must be recomputed, and relocalisation still works.
  std::mt19937_64 rng(99);
  TrainingSet set(synthetic::syntheticKind(kDim));
  for (int i = 0; i < 10; ++i) set.addImage(synthetic::perturbed(world().scene.descriptors, 0.05f, rng));
  VocabularyTrainingOptions options;
  options.levels = 3;
  options.seed = 77;
  auto other = std::make_shared<const Vocabulary>(trainVocabulary(set, options));
  ASSERT_NE(other->fingerprint(), world().vocabulary->fingerprint());
  LoopClosure loop(other, configFor(false));
  loop.loadMap(dir / "map.bin");
  const CircleRun later(100.0, 100.0 + 0.3 * kLapSeconds, 8);
  for (const auto& kf : later.keyframes) loop.addKeyframe(kf);
  EXPECT_TRUE(loop.relocalised());
}

TEST(LoopClosure, BadKeyframesAreRefused) {
  const CircleRun run(0.0, 2.0, 9);
  LoopClosure loop(world().vocabulary, configFor(false));
  loop.addKeyframe(run.keyframes[1]);
  EXPECT_THROW(loop.addKeyframe(run.keyframes[0]), InputError) << "time going backwards";
  LoopKeyframeInput wrong = run.keyframes[2];
  std::mt19937_64 rng(1);
  wrong.descriptors = synthetic::randomDescriptors(static_cast<int>(wrong.normalized.size()), 32, rng);
  EXPECT_THROW(loop.addKeyframe(wrong), InputError) << "descriptor dimension";
}

}  // namespace
}  // namespace supervins::loop

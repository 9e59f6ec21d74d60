// TruthTrackTracker (the `supervins run --truth-tracks` diagnostic) on a hand-made depth folder:
// a camera looking at a wall 2 m away that slides 0.1 m sideways between two frames, so every
// true projection is known in closed form; a scripted inner tracker supplies observations with
// known errors. Then the command end to end on a short simulated flight written with --depth.

#include <cmath>
#include <deque>
#include <regex>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/error.h"
#include "supervins/pipeline/truth_tracks.h"
#include "support/short_sequence.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 160, kHeight = 120;
constexpr double kF = 100.0, kCx = 79.5, kCy = 59.5;
constexpr double kWall = 2.0;   // [m]
constexpr double kSlide = 0.1;  // camera moves +x by this between the frames [m]
constexpr TimestampNs kT0 = 1'000'000'000, kT1 = 1'050'000'000;

/// Hands out the frames it was given, one per track() call.
class ScriptedTracker : public FeatureTracker {
 public:
  explicit ScriptedTracker(std::deque<FeatureFrame> frames) : frames_(std::move(frames)) {}
  std::string name() const override { return "scripted"; }
  FeatureFrame track(const StereoImages& images) override {
    FeatureFrame frame = frames_.front();
    frames_.pop_front();
    frame.t = images.t;
    return frame;
  }
  const TrackingStats& lastStats() const override { return stats_; }

 private:
  std::deque<FeatureFrame> frames_;
  TrackingStats stats_;
};

FeatureObservation observation(FeatureId id, double u, double v) {
  FeatureObservation o;
  o.id = id;
  o.uv = {u, v};
  return o;
}

TrackerCameras monoCamera() {
  CameraCalibration c;
  c.intrinsics = {kF, kF, kCx, kCy};
  c.distortion = {0.0, 0.0, 0.0, 0.0};
  c.width = kWidth;
  c.height = kHeight;
  TrackerCameras cameras;
  cameras.cam0 = camera::makeCameraModel(c);
  return cameras;
}

/// mav0/cam0/depth with two views of the wall; `frame1_depth` is frame 1's depth image [mm]
/// (the wall, unless a test puts something in front of it). Frame 0's wall has a 1 m step
/// (3 m) in its right quarter, so a feature there sits on a smooth surface and one on the
/// step's edge does not.
fs::path writeDepthFolder(const std::string& name, const cv::Mat& frame1_depth) {
  const fs::path mav0 = test::scratchDir(name) / "mav0";
  const fs::path depth = mav0 / "cam0" / "depth";
  fs::create_directories(depth / "data");
  cv::Mat frame0(kHeight, kWidth, CV_16UC1, cv::Scalar(kWall * 1000));
  frame0.colRange(120, kWidth).setTo(3000);
  cv::imwrite((depth / "data" / "a.png").string(), frame0);
  cv::imwrite((depth / "data" / "b.png").string(), frame1_depth);
  test::writeText(depth / "data.csv",
                  fmt::format("#timestamp [ns],filename,p_WC_x [m],p_WC_y [m],p_WC_z [m],q_WC_w,q_WC_x,q_WC_y,q_WC_z\n"
                              "{},a.png,0,0,0,1,0,0,0\n{},b.png,{},0,0,1,0,0,0\n",
                              kT0, kT1, kSlide));
  return mav0;
}

cv::Mat wall() {
  return cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(kWall * 1000));
}

StereoImages imagesAt(TimestampNs t) {
  StereoImages images;
  images.t = t;
  return images;
}

/// Where a point seen at pixel (u, v) of frame 0 on the wall lies in frame 1.
Eigen::Vector2d trueInFrame1(double u, double v) {
  return {u - kF * kSlide / kWall, v};
}

TEST(TruthTracks, PutsEachLaterObservationAtItsTrueProjection) {
  const fs::path mav0 = writeDepthFolder("truth_tracks_true", wall());
  FeatureFrame f0, f1;
  f0.observations = {observation(1, 40.3, 30.7), observation(2, 90.0, 80.25)};
  // The inner tracker's later observations are off by 1.5 px and 0.8 px.
  const Eigen::Vector2d t1 = trueInFrame1(40.3, 30.7), t2 = trueInFrame1(90.0, 80.25);
  f1.observations = {observation(1, t1.x() + 1.5, t1.y()), observation(2, t2.x(), t2.y() - 0.8)};
  TruthTrackTracker tracker(std::make_unique<ScriptedTracker>(std::deque<FeatureFrame>{f0, f1}), monoCamera(), mav0,
                            TruthTrackOptions{});
  const FeatureFrame out0 = tracker.track(imagesAt(kT0));
  ASSERT_EQ(out0.observations.size(), 2u);
  EXPECT_LT((out0.observations[0].uv - Eigen::Vector2d(40.3, 30.7)).norm(), 1e-9) << "no noise: the first stays";
  const FeatureFrame out1 = tracker.track(imagesAt(kT1));
  ASSERT_EQ(out1.observations.size(), 2u);
  EXPECT_EQ(out1.observations[0].id, 1u);
  EXPECT_LT((out1.observations[0].uv - t1).norm(), 1e-6);
  EXPECT_LT((out1.observations[1].uv - t2).norm(), 1e-6);
  // The normalised-plane coordinates follow the pixel.
  const Eigen::Vector2d xy((t1.x() - kCx) / kF, (t1.y() - kCy) / kF);
  EXPECT_LT((out1.observations[0].xy - xy).norm(), 1e-9);
  EXPECT_NEAR(tracker.truthStats().meanCorrectionPx(), (1.5 + 0.8) / 2 / 2, 1e-6)
      << "over the four cam0 observations, two of them moved";
  EXPECT_EQ(tracker.truthStats().tracks_started, 2u);
}

/// Frame 1's depth: the wall, with something 1 m away in front of where the point seen at
/// (u, v) in frame 0 lands.
cv::Mat wallHidingPointOf(double u, double v) {
  cv::Mat depth = wall();
  const Eigen::Vector2d t = trueInFrame1(u, v);
  depth(cv::Rect(static_cast<int>(t.x()) - 3, static_cast<int>(t.y()) - 3, 7, 7)).setTo(1000);
  return depth;
}

TEST(TruthTracks, DropsTracksOffASmoothSurfaceAndCutsHiddenOnes) {
  const fs::path mav0 = writeDepthFolder("truth_tracks_drop", wallHidingPointOf(60.0, 20.0));  // track 3's
  FeatureFrame f0, f1;
  f0.observations = {observation(1, 40.0, 60.0), observation(2, 120.0, 60.0), observation(3, 60.0, 20.0),
                     observation(4, 0.2, 60.0)};
  f1.observations = {observation(1, 35.0, 60.0), observation(2, 115.0, 60.0), observation(3, 55.0, 20.0),
                     observation(4, 0.0, 60.0)};
  TruthTrackTracker tracker(std::make_unique<ScriptedTracker>(std::deque<FeatureFrame>{f0, f1}), monoCamera(), mav0,
                            TruthTrackOptions{});
  const FeatureFrame out0 = tracker.track(imagesAt(kT0));
  // Track 2 sits on the step's edge (column 120), track 4 at the border: both go.
  ASSERT_EQ(out0.observations.size(), 2u);
  EXPECT_EQ(out0.observations[0].id, 1u);
  EXPECT_EQ(out0.observations[1].id, 3u);
  const FeatureFrame out1 = tracker.track(imagesAt(kT1));
  ASSERT_EQ(out1.observations.size(), 1u) << "track 3 is hidden in frame 1";
  EXPECT_EQ(out1.observations[0].id, 1u);
  EXPECT_EQ(tracker.truthStats().tracks_off_surface, 2u);
  EXPECT_EQ(tracker.truthStats().tracks_hidden, 1u);
}

TEST(TruthTracks, TheControlRunDropsTheSameTracksAndKeepsThePixels) {
  const fs::path mav0 = writeDepthFolder("truth_tracks_control", wallHidingPointOf(60.0, 20.0));  // track 3's
  FeatureFrame f0, f1;
  f0.observations = {observation(1, 40.0, 60.0), observation(2, 120.0, 60.0), observation(3, 60.0, 20.0)};
  f1.observations = {observation(1, 33.0, 61.0), observation(2, 115.0, 60.0), observation(3, 55.0, 20.0)};
  TruthTrackOptions control;
  control.noise_px = 0.5;
  control.replace_pixels = false;
  TruthTrackTracker tracker(std::make_unique<ScriptedTracker>(std::deque<FeatureFrame>{f0, f1}), monoCamera(), mav0,
                            control);
  EXPECT_EQ(tracker.track(imagesAt(kT0)).observations.size(), 2u) << "track 2 is on the step's edge";
  const FeatureFrame out1 = tracker.track(imagesAt(kT1));
  ASSERT_EQ(out1.observations.size(), 1u) << "track 3 is hidden";
  EXPECT_EQ(out1.observations[0].uv, Eigen::Vector2d(33.0, 61.0)) << "the pixel as the inner tracker gave it";
  EXPECT_LT((out1.observations[0].xy - Eigen::Vector2d((33.0 - kCx) / kF, (61.0 - kCy) / kF)).norm(), 1e-9);
  // It still measures how far the pixels are from the truth (without the noise it does not add):
  // track 1 is 2 px and 1 px off in frame 1, the other two observations are exact.
  EXPECT_NEAR(tracker.truthStats().meanCorrectionPx(), std::hypot(2.0, 1.0) / 3, 1e-9);
}

TEST(TruthTracks, AddsWhiteNoiseOfTheAskedSizeReproducibly) {
  const fs::path mav0 = writeDepthFolder("truth_tracks_noise", wall());
  FeatureFrame f0, f1;
  FeatureId id = 1;
  for (int v = 10; v < 110; v += 10)
    for (int u = 25; u < 115; u += 3) {
      f0.observations.push_back(observation(id, u, v));
      const Eigen::Vector2d t = trueInFrame1(u, v);
      f1.observations.push_back(observation(id++, t.x(), t.y()));
    }
  auto run = [&](std::uint32_t seed) {
    TruthTrackTracker tracker(std::make_unique<ScriptedTracker>(std::deque<FeatureFrame>{f0, f1}), monoCamera(), mav0,
                              TruthTrackOptions{0.5, seed});
    tracker.track(imagesAt(kT0));
    return tracker.track(imagesAt(kT1));
  };
  const FeatureFrame a = run(1), b = run(1), c = run(2);
  ASSERT_EQ(a.observations.size(), f1.observations.size());
  double sum2 = 0.0;
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    sum2 += (a.observations[i].uv - f1.observations[i].uv).squaredNorm();
    EXPECT_EQ(a.observations[i].uv, b.observations[i].uv) << "the same seed, the same noise";
  }
  const double sigma = std::sqrt(sum2 / (2.0 * a.observations.size()));
  EXPECT_NEAR(sigma, 0.5, 0.05) << a.observations.size() << " observations";
  EXPECT_NE(a.observations[0].uv, c.observations[0].uv) << "another seed, other noise";
}

TEST(TruthTracks, RefusesAFolderWithoutDepth) {
  const fs::path mav0 = test::scratchDir("truth_tracks_none") / "mav0";
  fs::create_directories(mav0 / "cam0");
  try {
    TruthTrackTracker tracker(std::make_unique<ScriptedTracker>(std::deque<FeatureFrame>{}), monoCamera(), mav0,
                              TruthTrackOptions{});
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam0/depth/data.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--depth"), std::string::npos) << e.what();
  }
}

// ---- supervins run --truth-tracks ------------------------------------------------------------

// A 4 s stereo flight at half EuRoC resolution (as the report tests use), with or without depth.
fs::path shortSequence(const std::string& name, bool depth) {
  return test::halfResolutionSequence(name, 4.0, depth ? "--depth" : "");
}

std::string runLine(const fs::path& sequence, const fs::path& out, const std::string& extra) {
  return fmt::format("{} run --dataset {} --config {} --stereo --deterministic --progress 0 --out {} {}",
                     test::supervinsBinary().string(), sequence.string(),
                     (test::sourceDir() / "config" / "sim_stereo_imu.yaml").string(), out.string(), extra);
}

/// The number after `key` in the run's truth-tracks summary line; NaN when absent.
double summaryNumber(const std::string& output, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex(pattern))) return std::nan("");
  return std::stod(m[1].str());
}

// The truth must agree with what KLT tracked on a clean flight: if the depth images, the camera
// poses of depth/data.csv and the calibration were not registered to each other, the true
// projections would lie pixels away from the tracks.
TEST(TruthTracksCommand, MovesKltTracksBySubPixelAmountsOnACleanFlightAndStillTracks) {
  const fs::path sequence = shortSequence("truth_tracks_sequence", true);
  const fs::path dir = sequence.parent_path();
  const auto truth = test::runCommand(runLine(sequence, dir / "truth.tum", "--truth-tracks 0"));
  ASSERT_EQ(truth.exit_code, 0) << truth.output;
  const double distance = summaryNumber(truth.output, R"(mean distance of a cam0 pixel from the truth ([0-9.]+) px)");
  const double started = summaryNumber(truth.output, R"(; ([0-9]+) tracks from the depth image)");
  ASSERT_FALSE(std::isnan(distance)) << truth.output;
  EXPECT_GT(started, 100) << truth.output;
  EXPECT_GT(distance, 0.01) << "KLT's pixels are not the truth; the pixels were not compared";
  EXPECT_LT(distance, 1.0) << "half-resolution KLT tracks over 4 s of a clean flight lie well within a pixel";
  std::printf("KLT against the truth: mean %.3f px over %.0f tracks\n", distance, started);
  const auto control =
      test::runCommand(runLine(sequence, dir / "control.tum", "--truth-tracks 0 --truth-tracks-control"));
  ASSERT_EQ(control.exit_code, 0) << control.output;
  EXPECT_NE(control.output.find("control: the pixels kept"), std::string::npos) << control.output;
  EXPECT_NE(test::readText(dir / "truth.tum"), test::readText(dir / "control.tum")) << "the truth changed nothing";
}

// Issue 21's cause, as a test on a short difficult segment: KLT's track error grew with the
// track's age (MH04_dark: 0.16 px median at age 1, 0.43 px at age 20; docs/benchmarks.md,
// "Difficult motion"), and the estimate's error with it. 8 s of MH_04's motion in the dark
// preset at half resolution: with the shipped front end (klt_anchor_refine) observations 15 or
// more frames into their track lie no farther from the truth than those 1-2 frames in; with the
// key off they lie farther, as they did.
TEST(TruthTracksCommand, ShippedKltTracksDoNotDriftWithAgeOnADarkMachineHallSegment) {
  SUPERVINS_REQUIRE_SHARED(motion, "data/real/openvins_euroc_groundtruth/MH_04_difficult.csv");
  const fs::path dir = test::scratchDir("truth_tracks_dark_mh04");
  test::writeText(dir / "sim.yaml", "preset: dark\n" + test::halfResolutionRig() +
                                        fmt::format("motion: {{trajectory: \"{}\", start_offset_s: 10}}\n",
                                                    motion.string()));
  const fs::path sequence = dir / "seq";
  const auto sim = test::runCommand(fmt::format("{} sim --config {} --duration 8 --depth --out {}",
                                                test::supervinsBinary().string(), (dir / "sim.yaml").string(),
                                                sequence.string()));
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const fs::path shipped = test::sourceDir() / "config" / "sim_stereo_imu.yaml";
  std::string text = test::readText(shipped);
  const std::size_t key = text.find("klt_anchor_refine: 1");
  ASSERT_NE(key, std::string::npos) << "the shipped config refines against anchors";
  test::writeText(dir / "off.yaml", text.replace(key, 20, "klt_anchor_refine: 0"));
  struct Ages {
    double young = std::nan(""), old = std::nan("");
  };
  auto measure = [&](const fs::path& config, const std::string& name) {
    const auto r = test::runCommand(fmt::format(
        "{} run --dataset {} --config {} --stereo --deterministic --progress 0 --out {} --truth-tracks 0 "
        "--truth-tracks-control",
        test::supervinsBinary().string(), sequence.string(), config.string(), (dir / (name + ".tum")).string()));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    Ages a;
    a.young = summaryNumber(r.output, R"(ages 1-2: ([0-9.]+) px)");
    a.old = summaryNumber(r.output, R"(ages >= 15: ([0-9.]+) px)");
    EXPECT_FALSE(std::isnan(a.young) || std::isnan(a.old)) << r.output;
    return a;
  };
  const Ages on = measure(shipped, "on");
  const Ages off = measure(dir / "off.yaml", "off");
  std::printf("mean distance from the truth, ages 1-2 / >= 15: shipped %.3f / %.3f px, without anchors %.3f / %.3f px\n",
              on.young, on.old, off.young, off.old);
  // Measured when written (mean over the observations, so the tail counts): shipped 0.272 px at
  // ages 1-2 and 0.197 px at >= 15; without anchors 0.226 / 0.294 px.
  EXPECT_LT(on.old, on.young) << "the shipped tracks drift with age";
  EXPECT_GT(off.old, 1.15 * off.young) << "without the anchors the tracks no longer drift: the test lost its point";
  EXPECT_LT(on.old, 0.8 * off.old);
}

TEST(TruthTracksCommand, RefusesASequenceWithoutDepthAndOptionsWithoutTheFlag) {
  const fs::path sequence = shortSequence("truth_tracks_no_depth", false);
  const fs::path dir = sequence.parent_path();
  const auto r = test::runCommand(runLine(sequence, dir / "t.tum", "--truth-tracks 0.2"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cam0/depth/data.csv"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--depth"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "t.tum")) << "no trajectory from a refused run";
  const auto seed_alone = test::runCommand(runLine(sequence, dir / "t.tum", "--truth-tracks-seed 3"));
  EXPECT_EQ(seed_alone.exit_code, 2) << seed_alone.output;
  EXPECT_NE(seed_alone.output.find("--truth-tracks"), std::string::npos) << seed_alone.output;
  const auto negative = test::runCommand(runLine(sequence, dir / "t.tum", "--truth-tracks -1"));
  EXPECT_EQ(negative.exit_code, 2) << negative.output;
}

}  // namespace
}  // namespace supervins

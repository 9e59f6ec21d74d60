// The learned front end (extractor + LightGlue with the matching enhancement) on synthetic frames
// with known motion. The expectations come from the warps that made the frames, not from earlier
// runs of the tracker.
//
// The tracking tests run the `xfeat` front end with the real pretrained XFeat + LighterGlue-L3
// (../shared/weights, converted to safetensors at test time; skipped when absent): the shipped
// round-1 SuperPoint (models/, MODEL_CARD.md) puts most keypoints on the 8x8 cell borders and
// repeats only ~12 % of them under a 4 px shift (measured on these textures), too weak to test
// the tracker's own logic against ground truth. The shipped weights are checked for what does
// not depend on their quality: they load, track, keep ids fresh, and the mask radius holds.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/camera/pinhole_radtan.h"
#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"
#include "supervins/features/homography_ransac.h"
#include "supervins/frontend/learned_feature_tracker.h"
#include "support/check_list.h"
#include "support/test_support.h"
#include "synthetic_images.h"

namespace supervins {
namespace {

constexpr int kWidth = 752;
constexpr int kHeight = 480;
constexpr double kFocal = 460.0;
constexpr TimestampNs kFrameNs = 50'000'000;  // 20 Hz

std::shared_ptr<const camera::CameraModel> distortionFreeCamera() {
  return std::make_shared<camera::PinholeRadtan>(kWidth, kHeight, Eigen::Vector4d(kFocal, kFocal, 376.0, 240.0),
                                                 std::array<double, 4>{0.0, 0.0, 0.0, 0.0});
}

TrackerCameras monoCameras() {
  return TrackerCameras{distortionFreeCamera(), nullptr, Eigen::Isometry3d::Identity()};
}

TrackerCameras stereoCameras(double baseline) {
  Eigen::Isometry3d T_l_r = Eigen::Isometry3d::Identity();
  T_l_r.translation() = Eigen::Vector3d(baseline, 0.0, 0.0);
  return TrackerCameras{distortionFreeCamera(), distortionFreeCamera(), T_l_r};
}

// The shipped weights, as config/models.yaml names them.
FrontendConfig shippedConfig() {
  FrontendConfig c;
  c.extractor_weight_path = (test::sourceDir() / "models" / "superpoint_supervins.safetensors").string();
  c.matcher_weight_path = (test::sourceDir() / "models" / "lightglue_supervins.safetensors").string();
  c.max_cnt = 150;
  c.min_dist = 20.0;
  c.match_score_threshold = 0.2;
  c.ransac_reproj_threshold = 3.0;
  c.learned.long_side = 376;
  c.learned.max_keypoints = 400;
  return c;
}

std::unique_ptr<LearnedFeatureTracker> makeTracker(const FrontendConfig& c, const TrackerCameras& cameras) {
  LearnedNetworks n;
  n.extractor_weights = c.extractor_weight_path;
  n.matcher_weights = c.matcher_weight_path;
  if (!c.learned.xfeat_weight_path.empty()) {
    n.name = "xfeat";
    n.extractor = LearnedExtractorKind::kXFeat;
    n.extractor_weights = c.learned.xfeat_weight_path;
    n.matcher_weights = c.learned.lighterglue_weight_path;
  }
  return std::make_unique<LearnedFeatureTracker>(c, cameras, n);
}

// XFeat + LighterGlue-L3 converted once per test run into a scratch folder; nullopt when
// ../shared or Debian's python3-onnx is absent; throws (the test fails) when the conversion fails
// although both are there.
std::optional<FrontendConfig> xfeatConfig() {
  const auto shared = test::sharedDir();
  if (!shared) return std::nullopt;
  const auto weights = *shared / "weights" / "xfeat_lightglue_onnx";
  if (!std::filesystem::exists(weights / "lighterglue_L3.onnx")) return std::nullopt;
  static const std::filesystem::path dir = test::scratchDir("learned_xfeat");
  const auto script = (test::sourceDir() / "training" / "onnx_to_safetensors.py").string();
  for (const auto& [onnx, out] : {std::pair{"xfeat_1024_640x360.onnx", "xfeat.safetensors"},
                                  std::pair{"lighterglue_L3.onnx", "lighterglue_l3.safetensors"}}) {
    if (std::filesystem::exists(dir / out)) continue;
    const auto r = test::runCommand("/usr/bin/python3 " + script + " " + (weights / onnx).string() + " " +
                                    (dir / out).string() + " 2>&1");
    if (r.exit_code != 0) {
      // A skip only where the converter cannot run; with python3-onnx there, a failure.
      if (test::runCommand("/usr/bin/python3 -c 'import onnx'").exit_code != 0) return std::nullopt;
      throw std::runtime_error("converting " + (weights / onnx).string() + " failed: " + r.output);
    }
  }
  FrontendConfig c = shippedConfig();
  c.learned.xfeat_weight_path = (dir / "xfeat.safetensors").string();
  c.learned.lighterglue_weight_path = (dir / "lighterglue_l3.safetensors").string();
  return c;
}

#define REQUIRE_XFEAT(config)                                                  \
  const std::optional<FrontendConfig> config##_maybe = xfeatConfig();          \
  const cv::Mat real_scene = realScene();                                      \
  if (!config##_maybe || real_scene.empty())                                   \
    GTEST_SKIP() << "../shared (XFeat weights, V1_01) or python3-onnx absent"; \
  FrontendConfig config = *config##_maybe

std::map<FeatureId, Eigen::Vector2d> pixelsById(const FeatureFrame& frame, int camera) {
  std::map<FeatureId, Eigen::Vector2d> out;
  for (const auto& o : frame.observations)
    if (o.camera == camera) out[o.id] = o.uv;
  return out;
}

Eigen::Vector2d apply(const cv::Matx33d& H, const Eigen::Vector2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

// A textured scene: the blurred-noise texture of the KLT tests (blob size 4 px, so that the
// 2x-downscaled network image still has corners).
cv::Mat scene(std::uint32_t seed = 11) {
  return test::makeTexture(kWidth + 80, kHeight + 80, seed, 4.0);
}

// A real scene for the pretrained networks: frame 20 of the V1_01 clip (../shared), scaled by
// ~1.1 to leave the 40 px margin view() pans in. Empty when the clip is absent.
cv::Mat realScene() {
  const auto shared = test::sharedDir();
  if (!shared) return {};
  std::vector<std::filesystem::path> files;
  const auto dir = *shared / "data" / "real" / "kimera_micro_euroc_V1_01" / "mav0" / "cam0" / "data";
  if (!std::filesystem::is_directory(dir)) return {};
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.size() <= 20) return {};
  const cv::Mat frame = cv::imread(files[20].string(), cv::IMREAD_GRAYSCALE);
  cv::Mat out;
  if (!frame.empty()) cv::resize(frame, out, cv::Size(kWidth + 80, kHeight + 80), 0, 0, cv::INTER_LINEAR);
  return out;
}

cv::Mat view(const cv::Mat& texture, double dx, double dy) {
  return test::shifted(texture, dx - 40.0, dy - 40.0, cv::Size(kWidth, kHeight));
}

std::vector<double> sortedErrors(const FeatureFrame& a, const FeatureFrame& b, const cv::Matx33d& H) {
  const auto before = pixelsById(a, 0);
  std::vector<double> errors;
  for (const auto& [id, uv] : pixelsById(b, 0)) {
    const auto it = before.find(id);
    if (it != before.end()) errors.push_back((uv - apply(H, it->second)).norm());
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

TEST(LearnedFeatureTracker, TracksFollowAKnownHomography) {
  REQUIRE_XFEAT(config);
  const cv::Mat texture = view(real_scene, 0, 0);
  const double a = 2.0 * M_PI / 180.0;
  const double s = 1.02;
  const cv::Matx33d to_centre(1, 0, -376, 0, 1, -240, 0, 0, 1);
  const cv::Matx33d from_centre(1, 0, 376 + 6.3, 0, 1, 240 - 3.7, 0, 0, 1);
  const cv::Matx33d rotate_zoom(s * std::cos(a), -s * std::sin(a), 0, s * std::sin(a), s * std::cos(a), 0, 0, 0, 1);
  const cv::Matx33d H = from_centre * rotate_zoom * to_centre;

  auto tracker = makeTracker(config, monoCameras());
  const FeatureFrame first = tracker->track({0, texture, {}});
  const FeatureFrame second = tracker->track({kFrameNs, test::warpByHomography(texture, H, texture.size()), {}});
  ASSERT_GE(first.observations.size(), 100U) << "the texture should give plenty of keypoints";
  const auto errors = sortedErrors(first, second, H);
  std::cout << "tracked " << errors.size() << " of " << first.observations.size() << ", median error "
            << (errors.empty() ? -1 : errors[errors.size() / 2]) << " px, max " << (errors.empty() ? -1 : errors.back())
            << ", ransac rejected " << tracker->lastStats().rejected_ransac << "\n";
  // LighterGlue-L3 is the first half of LighterGlue: on this pair about half of its matches of
  // XFeat's top-400 fall within 2 px of the truth (measured with the networks alone), so RANSAC
  // leaves roughly a third of the tracks; a quarter is the floor.
  ASSERT_GE(errors.size(), 0.25 * first.observations.size());
  EXPECT_LT(errors[errors.size() / 2], 1.5);
  // Survivors fit RANSAC's model within its 3 px threshold; that model, fitted to noisy
  // keypoints, may differ from the true H by up to ~1 px inside the image: 90 % within 4 px.
  EXPECT_LT(errors[errors.size() * 9 / 10], 4.0);
}

// Five frames of a 4 px/frame pan: how many ids were carried from one frame to the next (over the
// four pairs), how many of those moved by the true motion, and the id / max_cnt / mask checks.
struct PanTracking {
  int carried = 0;
  int carried_right = 0;
  ::testing::AssertionResult checks = ::testing::AssertionSuccess();
};

PanTracking trackPanCheckingIdsAndMaskRadius(const FrontendConfig& config, const cv::Mat& texture) {
  test::CheckList checks;
  auto tracker = makeTracker(config, monoCameras());
  std::map<FeatureId, int> seen;  // id -> frames seen in
  std::map<FeatureId, Eigen::Vector2d> previous;
  int carried = 0, carried_right = 0;
  std::set<FeatureId> all_ids;
  FeatureId largest_before = 0;
  for (int k = 0; k < 5; ++k) {
    const FeatureFrame frame = tracker->track({k * kFrameNs, view(texture, -4.0 * k, 1.5 * k), {}});
    const auto& stats = tracker->lastStats();
    // New ids are fresh: larger than every id handed out before.
    int fresh = 0;
    for (const auto& o : frame.observations) {
      ++seen[o.id];
      if (all_ids.insert(o.id).second) {
        ++fresh;
        if (k > 0) {
          checks.expect(o.id > largest_before,
                        fmt::format("frame {}: new id {} is not above {}", k, o.id, largest_before));
        }
      }
    }
    checks.expect(fresh == stats.detected,
                  fmt::format("frame {}: {} fresh ids, {} detected", k, fresh, stats.detected));
    checks.expect(static_cast<int>(frame.observations.size()) <= config.max_cnt,
                  fmt::format("frame {}: {} tracks above max_cnt {}", k, frame.observations.size(), config.max_cnt));
    for (const auto& o : frame.observations) largest_before = std::max(largest_before, o.id);
    // A carried id must be the same point: moved by the pan (-4, 1.5) px, within RANSAC's 3 px
    // threshold plus ~1 px for the two independent detections' localisation.
    for (const auto& o : frame.observations) {
      const auto it = previous.find(o.id);
      if (it == previous.end()) continue;
      ++carried;
      if ((o.uv - it->second - Eigen::Vector2d(-4.0, 1.5)).norm() < 4.0) ++carried_right;
    }
    previous = pixelsById(frame, 0);
    // Sorted by id, as the estimator expects.
    for (std::size_t i = 1; i < frame.observations.size(); ++i)
      checks.expect(frame.observations[i - 1].id < frame.observations[i].id,
                    fmt::format("frame {}: ids not ascending at {}", k, i));
    // The mask radius: no two tracks closer than min_dist. The masks are rasterised discs on
    // integer pixels and a point is tested at its rounded pixel, so two kept points may come
    // within min_dist - 1.5 px (0.71 px of rounding each, plus the disc's edge pixel), not closer.
    for (std::size_t i = 0; i < frame.observations.size(); ++i)
      for (std::size_t j = i + 1; j < frame.observations.size(); ++j)
        checks.expect((frame.observations[i].uv - frame.observations[j].uv).norm() >= config.min_dist - 1.5,
                      fmt::format("frame {}: tracks {} and {} closer than min_dist - 1.5", k, i, j));
    if (k > 0) {
      checks.expect(stats.tracked > 0, fmt::format("frame {}: nothing tracked", k));
    }
  }
  int persistent = 0;
  for (const auto& [id, n] : seen) persistent += n == 5 ? 1 : 0;
  std::cout << "ids seen in all 5 frames: " << persistent << " of " << seen.size() << "; carried " << carried << ", "
            << carried_right << " of them by the true motion\n";
  return {carried, carried_right, checks.result()};
}

TEST(LearnedFeatureTracker, IdsPersistAndTheMaskRadiusHolds) {
  REQUIRE_XFEAT(config);
  // Four frame pairs of up to 150 tracks each: with about half of the matches right (see
  // TracksFollowAKnownHomography), at least a quarter of the 600 track slots are carried on,
  // and RANSAC must have left almost only right ones: 95 % by the true motion.
  const PanTracking pan = trackPanCheckingIdsAndMaskRadius(config, real_scene);
  EXPECT_TRUE(pan.checks);
  EXPECT_GE(pan.carried, 150);
  EXPECT_GE(pan.carried_right, 0.95 * pan.carried);
}

TEST(LearnedFeatureTracker, ShippedWeightsTrackWithFreshIdsAndTheMaskRadius) {
  // The id, sorting, max_cnt and mask-radius checks hold whatever the weights' quality.
  EXPECT_TRUE(trackPanCheckingIdsAndMaskRadius(shippedConfig(), scene()).checks);
}

// An independently moving block (12 px down, against a 5 px left pan of the background) gives
// LightGlue correct matches that no single homography explains; RANSAC must remove them.
TEST(LearnedFeatureTracker, RansacRemovesAnIndependentlyMovingObject) {
  REQUIRE_XFEAT(xfeat);
  const cv::Mat background = real_scene;
  const cv::Mat mover_texture = scene(29);
  const cv::Rect box(250, 140, 220, 200);
  auto make = [&](double bg_dx, double mover_dy) {
    cv::Mat image = view(background, bg_dx, 0.0);
    cv::Mat mover = test::shifted(mover_texture, -40.0, mover_dy - 40.0, box.size());
    mover.copyTo(image(box));
    return image;
  };
  for (const bool ransac : {false, true}) {
    FrontendConfig config = xfeat;
    config.learned.ransac_model = ransac ? LearnedRansacModel::kHomography : LearnedRansacModel::kNone;
    auto tracker = makeTracker(config, monoCameras());
    const FeatureFrame first = tracker->track({0, make(0.0, 0.0), {}});
    const FeatureFrame second = tracker->track({kFrameNs, make(-5.0, 12.0), {}});
    const auto before = pixelsById(first, 0);
    int background_tracks = 0, mover_tracks = 0;
    for (const auto& [id, uv] : pixelsById(second, 0)) {
      const auto it = before.find(id);
      if (it == before.end()) continue;
      const Eigen::Vector2d motion = uv - it->second;
      // Classify by the motion the images were made with (a wrong match fits neither).
      if ((motion - Eigen::Vector2d(-5, 0)).norm() < 3.0) ++background_tracks;
      if ((motion - Eigen::Vector2d(0, 12)).norm() < 3.0) ++mover_tracks;
    }
    std::cout << (ransac ? "with" : "without") << " RANSAC: background " << background_tracks << ", mover "
              << mover_tracks << ", rejected " << tracker->lastStats().rejected_ransac << "\n";
    EXPECT_GE(background_tracks, 40);
    if (ransac) {
      EXPECT_EQ(mover_tracks, 0);
      EXPECT_GT(tracker->lastStats().rejected_ransac, 0);
    } else {
      // The control: without RANSAC the mover's tracks are there to be removed.
      EXPECT_GE(mover_tracks, 5);
    }
  }
}

// A region that goes blank for one frame (an occlusion, a flash) loses its tracks; when it comes
// back, recovery gives those points their old ids. Without recovery they come back as new ids.
// Both temporal matchers: LightGlue misses the blanked points; the hybrid's KLT loses them and
// LightGlue finds them again among the third frame's unclaimed keypoints.
TEST(LearnedFeatureTracker, PointsMissedForOneFrameAreRecovered) {
  REQUIRE_XFEAT(xfeat);
  const cv::Mat& texture = real_scene;
  const cv::Rect hidden(0, 0, kWidth / 2, kHeight);
  for (const auto matcher : {LearnedTemporalMatcher::kLightGlue, LearnedTemporalMatcher::kKlt})
    for (const int recovery_frames : {0, 2}) {
      SCOPED_TRACE(matcher == LearnedTemporalMatcher::kKlt ? "hybrid (KLT tracking)" : "LightGlue tracking");
      FrontendConfig config = xfeat;
      config.learned.temporal_matcher = matcher;
      config.learned.recovery_frames = recovery_frames;
      auto tracker = makeTracker(config, monoCameras());
      const FeatureFrame first = tracker->track({0, view(texture, 0, 0), {}});
      cv::Mat occluded = view(texture, -3.0, 0.0);
      occluded(hidden).setTo(cv::Scalar(128));
      const FeatureFrame second = tracker->track({kFrameNs, occluded, {}});
      const FeatureFrame third = tracker->track({2 * kFrameNs, view(texture, -6.0, 0.0), {}});
      const auto a = pixelsById(first, 0);
      const auto b = pixelsById(second, 0);
      int missed = 0;  // first-frame tracks the second frame does not have
      for (const auto& [id, uv] : a) missed += b.count(id) ? 0 : 1;
      int returned = 0, returned_right = 0, returned_exact = 0;
      for (const auto& [id, uv] : pixelsById(third, 0)) {
        if (b.count(id) || !a.count(id)) continue;  // only ids missed in the second frame
        ++returned;
        const double error = (uv - a.at(id) - Eigen::Vector2d(-6, 0)).norm();
        if (error < 3.0) ++returned_right;
        if (error < 0.5) ++returned_exact;
      }
      std::cout << "recovery_frames " << recovery_frames << ": " << missed << " missed, " << returned << " ids back ("
                << returned_right << " at the right place, " << returned_exact << " within 0.5 px), recovered stat "
                << tracker->lastLearnedStats().recovered << ", dropped by the refinement "
                << tracker->lastLearnedStats().recovered_dropped << "\n";
      if (recovery_frames == 0) {
        EXPECT_EQ(returned, 0);
      } else {
        // A third to a half of the missed points are re-detected and matched by LighterGlue-L3 (29
        // of 77 for LightGlue tracking, 25 of 50 for the hybrid, whose KLT keeps more of the
        // visible half's tracks and so misses fewer).
        if (matcher == LearnedTemporalMatcher::kLightGlue) {
          EXPECT_GE(returned, 20);
        } else {
          EXPECT_GE(returned, missed / 4);
          EXPECT_GE(missed, 30);  // the blanked half held tracks
        }
        // A recovered id must be the same point: at its first-frame position moved by the 6 px pan.
        EXPECT_GE(returned_right, 0.9 * returned);
        // The hybrid's are at KLT's precision, not the keypoints' (~1.5 px at 376 px): each
        // recovered position is refined by KLT from where the point was last seen, two frames back.
        if (matcher == LearnedTemporalMatcher::kKlt) {
          EXPECT_GE(returned_exact, 0.9 * returned);
        }
        EXPECT_EQ(tracker->lastLearnedStats().recovered, returned);
      }
    }
}

// Stereo on a fronto-parallel plane at depth Z: the right image is the left one moved by the
// disparity f * b / Z, so every right observation must sit that far left of its left one.
TEST(LearnedFeatureTracker, StereoMatchesFollowTheDisparityAndTheEpipolarLine) {
  REQUIRE_XFEAT(config);
  const cv::Mat& texture = real_scene;
  const double baseline = 0.11, depth = 5.06;
  const double disparity = kFocal * baseline / depth;                // 10 px
  config.learned.stereo_matcher = LearnedStereoMatcher::kLightGlue;  // the paper's stereo (the default is KLT)
  auto tracker = makeTracker(config, stereoCameras(baseline));
  const FeatureFrame frame = tracker->track({0, view(texture, 0, 0), view(texture, -disparity, 0)});
  const auto left = pixelsById(frame, 0);
  const auto right = pixelsById(frame, 1);
  std::vector<double> errors;
  for (const auto& [id, uv] : right) errors.push_back((uv - left.at(id) - Eigen::Vector2d(-disparity, 0)).norm());
  std::sort(errors.begin(), errors.end());
  std::cout << right.size() << " of " << left.size() << " in the right image, median error "
            << (errors.empty() ? -1 : errors[errors.size() / 2]) << ", max " << (errors.empty() ? -1 : errors.back())
            << ", epipolar rejected " << tracker->lastStats().stereo_rejected << "\n";
  // About half of LighterGlue-L3's matches are right (see TracksFollowAKnownHomography), and the
  // epipolar check removes the off-line ones: at least a third of the tracks are found.
  EXPECT_GE(right.size(), left.size() / 3);
  ASSERT_FALSE(errors.empty());
  EXPECT_LT(errors[errors.size() / 2], 1.5);
  // Along the epipolar line the check cannot see a wrong match; those are the matcher's. The
  // large majority must be at the true disparity.
  EXPECT_LT(errors[errors.size() * 3 / 4], 2.0);
  // The epipolar check (2 px of the 460 px virtual focal length = 2 px here) bounds the
  // vertical error; horizontally a match may be off by the keypoints' localisation error.
  for (const auto& [id, uv] : right) EXPECT_LT(std::abs(uv.y() - left.at(id).y()), 2.0 + 1e-6);
}

// learned_stereo_matcher: klt finds each left track in the right image by KLT (no second
// network pass); it does not depend on the networks' quality, so the shipped weights do. The
// right image is the left one shifted by the disparity of a fronto-parallel plane: every right
// observation must sit at that disparity, to KLT's sub-pixel accuracy; a vertical offset the
// calibration does not explain must be refused by the epipolar check.
TEST(LearnedFeatureTracker, KltStereoMatchesFollowTheDisparity) {
  const cv::Mat texture = scene(5);
  const double baseline = 0.11, depth = 5.06;
  const double disparity = kFocal * baseline / depth;  // 10 px
  FrontendConfig config = shippedConfig();
  config.learned.stereo_matcher = LearnedStereoMatcher::kKlt;
  auto tracker = makeTracker(config, stereoCameras(baseline));
  const FeatureFrame frame = tracker->track({0, view(texture, 0, 0), view(texture, -disparity, 0)});
  const auto left = pixelsById(frame, 0);
  const auto right = pixelsById(frame, 1);
  ASSERT_GE(left.size(), 50U);
  // KLT on a pure shift of a textured image loses only points near the border (the right image
  // lacks the 10 px the shift brings in) and those the backward check refuses.
  EXPECT_GE(right.size(), left.size() * 8 / 10) << right.size() << " of " << left.size();
  EXPECT_EQ(tracker->lastStats().stereo_matched, static_cast<int>(right.size()));
  for (const auto& [id, uv] : right) {
    // 0.1 px: the interpolated shift of a smooth texture, KLT's convergence (epsilon 0.01 px)
    // and the forward-backward check (0.5 px) leave well under that, for windows (21 px) that
    // lie inside the image; nearer the border the window sees the padding.
    const bool inside = uv.x() >= 11 && uv.y() >= 11 && uv.x() < kWidth - 11 && uv.y() < kHeight - 11;
    if (!inside) continue;
    EXPECT_NEAR(uv.x(), left.at(id).x() - disparity, 0.1) << id;
    EXPECT_NEAR(uv.y(), left.at(id).y(), 0.1) << id;
  }

  // 6 px off the epipolar line (the threshold is 2 px of the virtual 460 px focal = 2 px here).
  auto off_line = makeTracker(config, stereoCameras(baseline));
  const FeatureFrame shifted = off_line->track({0, view(texture, 0, 0), view(texture, -disparity, -6.0)});
  EXPECT_TRUE(pixelsById(shifted, 1).empty());
  EXPECT_GE(off_line->lastStats().stereo_rejected, static_cast<int>(pixelsById(shifted, 0).size()) / 2);
}

// The hybrid (learned_klt_continue): when LightGlue gives nothing (here: a score threshold no
// match reaches), KLT keeps the tracks, with their ids, at the true motion; without it every
// track is lost.
TEST(LearnedFeatureTracker, KltContinuesTracksLightGlueMissed) {
  REQUIRE_XFEAT(xfeat);
  for (const bool klt_continue : {false, true}) {
    FrontendConfig config = xfeat;
    config.match_score_threshold = 1.0;  // a match probability is < 1: LightGlue keeps none
    config.learned.klt_continue = klt_continue;
    auto tracker = makeTracker(config, monoCameras());
    const FeatureFrame first = tracker->track({0, view(real_scene, 0, 0), {}});
    const FeatureFrame second = tracker->track({kFrameNs, view(real_scene, -3.0, 1.0), {}});
    const auto before = pixelsById(first, 0);
    int carried = 0, right = 0;
    for (const auto& [id, uv] : pixelsById(second, 0)) {
      const auto it = before.find(id);
      if (it == before.end()) continue;
      ++carried;
      // KLT alone: VINS' 0.5 px backward check, so within 1 px of the true motion.
      if ((uv - it->second - Eigen::Vector2d(-3.0, 1.0)).norm() < 1.0) ++right;
    }
    EXPECT_EQ(tracker->lastLearnedStats().matches, 0);
    if (!klt_continue) {
      EXPECT_EQ(carried, 0);
    } else {
      // Most of the first frame's tracks are textured enough for KLT; all must be right.
      EXPECT_GE(carried, 0.7 * static_cast<double>(before.size()));
      EXPECT_EQ(right, carried);
      EXPECT_EQ(tracker->lastLearnedStats().klt_continued, carried);
    }
  }
}

// The hybrid (the `hybrid` front end: learned_temporal_matcher klt): KLT carries the tracks, so
// a carried id moves by the true motion to KLT's precision whatever the networks' quality (the
// shipped weights here), and LightGlue does not run while no track is lost.
TEST(LearnedFeatureTracker, HybridCarriesTracksByKltAtTheTrueMotion) {
  const cv::Mat texture = scene(7);
  const std::unique_ptr<FeatureTracker> made = makeLearnedFeatureTracker("hybrid", shippedConfig(), monoCameras());
  ASSERT_EQ(made->name(), "hybrid");
  auto* tracker = dynamic_cast<LearnedFeatureTracker*>(made.get());
  ASSERT_NE(tracker, nullptr);
  const FeatureFrame first = tracker->track({0, view(texture, 0, 0), {}});
  const FeatureFrame second = tracker->track({kFrameNs, view(texture, -3.0, 1.0), {}});
  const auto before = pixelsById(first, 0);
  ASSERT_GE(before.size(), 50U);
  int carried = 0;
  for (const auto& [id, uv] : pixelsById(second, 0)) {
    const auto it = before.find(id);
    if (it == before.end()) continue;
    ++carried;
    // As in KltStereoMatchesFollowTheDisparity: 0.1 px for windows (21 px) inside the image.
    const bool inside = uv.x() >= 11 && uv.y() >= 11 && uv.x() < kWidth - 11 && uv.y() < kHeight - 11;
    if (!inside) continue;
    EXPECT_NEAR(uv.x(), it->second.x() - 3.0, 0.1) << id;
    EXPECT_NEAR(uv.y(), it->second.y() + 1.0, 0.1) << id;
  }
  const LearnedTrackingStats& learned = tracker->lastLearnedStats();
  const TrackingStats& stats = tracker->lastStats();
  // A textured pan: KLT keeps nearly every track (those at the border excepted).
  EXPECT_GE(carried, 0.8 * static_cast<double>(before.size())) << carried << " of " << before.size();
  EXPECT_EQ(carried, learned.klt_tracked - stats.rejected_ransac - stats.dropped_by_mask);
  EXPECT_EQ(learned.matches, 0);
  EXPECT_EQ(learned.recovered, 0);

  // The same frames through the LightGlue tracker: its tracks are matched, not KLT-tracked.
  auto lightglue = makeTracker(shippedConfig(), monoCameras());
  lightglue->track({0, view(texture, 0, 0), {}});
  lightglue->track({kFrameNs, view(texture, -3.0, 1.0), {}});
  EXPECT_EQ(lightglue->lastLearnedStats().klt_tracked, 0);
  EXPECT_GT(lightglue->lastLearnedStats().matches, 0);
}

::testing::AssertionResult outliersRemoved(int method) {
  // 200 points on the normalised plane moved by a known homography, 40 of them replaced by
  // points 5-40 virtual px away from where the model puts them.
  cv::RNG rng(7);
  const Eigen::Matrix3d H = (Eigen::Matrix3d() << 1.01, -0.02, 0.01, 0.02, 0.99, -0.005, 0.001, 0.0, 1.0).finished();
  std::vector<Eigen::Vector2d> a, b;
  std::vector<bool> outlier;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d p(rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5));
    Eigen::Vector2d q = (H * p.homogeneous()).hnormalized();
    q += Eigen::Vector2d(rng.gaussian(0.2), rng.gaussian(0.2)) / kFocal;  // 0.2 px noise
    const bool bad = i % 5 == 0;
    if (bad) {
      const double angle = rng.uniform(0.0, 2 * M_PI), dist = rng.uniform(5.0, 40.0) / kFocal;
      q += dist * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    a.push_back(p);
    b.push_back(q);
    outlier.push_back(bad);
  }
  features::HomographyRansac ransac({1.0, kFocal, 0.995, method});
  std::vector<std::uint8_t> inliers;
  ransac.reject(a, b, inliers);
  int kept_outliers = 0, lost_inliers = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    kept_outliers += outlier[i] && inliers[i] ? 1 : 0;
    lost_inliers += !outlier[i] && !inliers[i] ? 1 : 0;
  }
  test::CheckList checks;
  checks.expect(kept_outliers == 0, "no outlier kept (kept " + std::to_string(kept_outliers) + ")");
  // 0.2 px noise against a 1 px threshold: the noise alone loses almost none, but the model is
  // fitted from noisy minimal samples, so inliers near the threshold may fall out: at most 5 %.
  checks.expect(lost_inliers <= 8, "at most 8 inliers lost (lost " + std::to_string(lost_inliers) + ")");
  return checks.result();
}

// klt_anchor_refine in the learned trackers: KLT carries (hybrid) or refines (superpoint) the
// tracks from frame to frame, so their errors add up as KLT's do; refined against the patch each
// track started with, they do not (the KLT tracker's test of the same flight has the numbers).
TEST(LearnedFeatureTracker, AnchorRefinementKeepsOldTracksWhereTheyStarted) {
  // LightGlue with the shipped weights keeps few of this noise texture's tracks for 30 frames
  // (9 here; KLT, which carries the hybrid's, 116), hence the smaller count for superpoint.
  for (const auto& [name, least_tracks] : {std::pair{"hybrid", 40U}, std::pair{"superpoint", 5U}}) {
    FrontendConfig plain = shippedConfig();
    plain.learned.klt_refine = true;
    plain.learned.klt_continue = true;
    FrontendConfig anchored = plain;
    anchored.klt_anchor_refine = true;
    const cv::Size size(kWidth, kHeight);
    auto plain_tracker = makeLearnedFeatureTracker(name, plain, monoCameras());
    auto anchored_tracker = makeLearnedFeatureTracker(name, anchored, monoCameras());
    const std::vector<double> drifting = test::errorsAfterPlaneFlight(*plain_tracker, 30, size);
    int dropped = 0;
    const std::vector<double> refined = test::errorsAfterPlaneFlight(*anchored_tracker, 30, size, &dropped);
    ASSERT_GE(drifting.size(), least_tracks) << name;
    ASSERT_GE(refined.size(), least_tracks) << name << ": the refinement must not drop tracks that are right";
    const double drift_median = drifting[drifting.size() / 2];
    const double refined_median = refined[refined.size() / 2];
    EXPECT_LT(refined_median, 0.5 * drift_median)
        << name << ": median after 30 frames " << refined_median << " px with, " << drift_median << " px without";
    EXPECT_LT(refined_median, 0.1) << name;
    EXPECT_LT(dropped, 10) << name;
  }
}

TEST(HomographyRansac, RemovesInjectedOutliers) {
  EXPECT_TRUE(outliersRemoved(cv::RANSAC));
}

// learned_ransac_method: magsac, OpenCV's USAC MAGSAC++ with the same threshold as its largest.
TEST(HomographyRansac, MagsacRemovesInjectedOutliers) {
  EXPECT_TRUE(outliersRemoved(cv::USAC_MAGSAC));
}

TEST(LearnedFeatureTracker, MissingWeightsNameTheKey) {
  FrontendConfig config = shippedConfig();
  config.extractor_weight_path = "/nonexistent/superpoint.safetensors";
  try {
    makeLearnedFeatureTracker("superpoint", config, monoCameras());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("extractor_weight_path"), std::string::npos) << e.what();
  }
  try {
    makeLearnedFeatureTracker("xfeat", config, monoCameras());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("xfeat_weight_path"), std::string::npos) << e.what();
  }
}

// The fallback threshold (superpoint_min_keypoints / superpoint_keypoint_threshold_min): on an
// image whose contrast is too low for the first threshold it makes up the count from the peaks
// below it, strongest first, after the ones the first threshold keeps; where enough pass, the
// output is what it was without the fallback.
TEST(LearnedExtractor, FallbackThresholdMakesUpTheCountWhereContrastIsLow) {
  const cv::Mat texture = test::makeTexture(kWidth, kHeight, 11);
  cv::Mat faint;
  texture.convertTo(faint, CV_8U, 0.03, 128.0 * 0.97);  // 128 +- 4 DN: a plain wall in a dark hall
  LearnedTrackerConfig plain_config = shippedConfig().learned;
  plain_config.max_keypoints = 300;
  LearnedTrackerConfig fallback_config = plain_config;
  fallback_config.min_keypoints = 200;
  fallback_config.keypoint_threshold_min = 0.0005;
  const auto weights = test::sourceDir() / "models" / "superpoint_supervins.safetensors";
  LearnedExtractor plain(learnedExtractorOptions(plain_config, LearnedExtractorKind::kSuperPoint, weights));
  LearnedExtractor fallback(learnedExtractorOptions(fallback_config, LearnedExtractorKind::kSuperPoint, weights));

  LearnedKeypoints a, b;
  plain.extract(faint, a);
  fallback.extract(faint, b);
  ASSERT_LT(a.size(), 100u) << "the faint texture no longer starves the first threshold";
  ASSERT_EQ(b.size(), 200u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(b.net.keypoints[i], a.net.keypoints[i]) << i;
    ASSERT_EQ(b.net.scores[i], a.net.scores[i]) << i;
  }
  for (std::size_t i = a.size(); i < b.size(); ++i) {
    EXPECT_LE(b.net.scores[i], plain_config.keypoint_threshold) << i;
    EXPECT_GT(b.net.scores[i], fallback_config.keypoint_threshold_min) << i;
    if (i > 0) {
      EXPECT_LE(b.net.scores[i], b.net.scores[i - 1]) << i;
    }
  }
  // The fallback's peaks are not handed on as "more keypoints" (loop closure's budget stays the
  // first threshold's).
  nn::Features more;
  fallback.moreKeypoints(b, 400, more);
  EXPECT_EQ(more.size(), b.size());

  // A constant frame (black, saturated, blank) gets nothing from the fallback although the
  // network's peaks there lie above its threshold; on a frame half black, half faint texture, the
  // fallback's keypoints lie in the textured half only.
  for (const int value : {0, 255, 128}) {
    const cv::Mat constant(kHeight, kWidth, CV_8UC1, cv::Scalar(value));
    plain.extract(constant, a);
    fallback.extract(constant, b);
    EXPECT_EQ(b.size(), a.size()) << "grey level " << value;
  }
  cv::Mat half = faint.clone();
  half(cv::Rect(0, 0, kWidth / 2, kHeight)).setTo(0);
  fallback.extract(half, b);
  EXPECT_GT(b.size(), 50u);
  for (std::size_t i = 0; i < b.size(); ++i) EXPECT_GE(b.uv[i].x(), kWidth / 2 - 8.0) << i;

  // Full contrast: more than 200 pass the first threshold and nothing changes.
  plain.extract(texture, a);
  fallback.extract(texture, b);
  ASSERT_GE(a.size(), 200u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(b.net.keypoints[i], a.net.keypoints[i]) << i;
    ASSERT_EQ(b.net.scores[i], a.net.scores[i]) << i;
  }
  EXPECT_EQ(b.net.descriptors, a.net.descriptors);
}

TEST(LearnedFeatureTracker, WrongImageSizeIsAnInputError) {
  auto tracker = makeTracker(shippedConfig(), monoCameras());
  EXPECT_THROW(tracker->track({0, cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), {}}), InputError);
}

}  // namespace
}  // namespace supervins

namespace supervins {
namespace {

// `text` as a learned-tracker config is refused with a ConfigError naming `key` and saying `why`.
void expectConfigRefused(const std::filesystem::path& dir, const std::string& text, const std::string& key,
                         const std::string& why) {
  test::writeText(dir / "bad.yaml", text);
  try {
    readLearnedTrackerConfig(YamlFile(dir / "bad.yaml"));
    FAIL() << text << " was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(key), std::string::npos) << what;
    EXPECT_NE(what.find(why), std::string::npos) << what;
  }
}

// The named-choice keys read their values and refuse anything else, listing the choices.
TEST(LearnedTrackerConfig, ChoiceKeysReadTheirValuesAndNameTheChoicesOnError) {
  const auto dir = test::scratchDir("learned_config");
  test::writeText(dir / "ok.yaml",
                  "learned_ransac_model: fundamental\nlearned_stereo_matcher: lightglue\n"
                  "learned_temporal_matcher: klt\nlearned_ransac_method: magsac\nsuperpoint_subpixel: corner\n"
                  "superpoint_subpixel_window: 7\n");
  const LearnedTrackerConfig ok = readLearnedTrackerConfig(YamlFile(dir / "ok.yaml"));
  EXPECT_EQ(ok.ransac_model, LearnedRansacModel::kFundamental);
  EXPECT_EQ(ok.stereo_matcher, LearnedStereoMatcher::kLightGlue);
  EXPECT_EQ(ok.temporal_matcher, LearnedTemporalMatcher::kKlt);
  EXPECT_EQ(ok.ransac_method, LearnedRansacMethod::kMagsac);
  EXPECT_EQ(ok.subpixel, "corner");
  EXPECT_EQ(ok.subpixel_window, 7);

  const auto expectRefused = [&](const std::string& text, const std::string& key, const std::string& choices) {
    expectConfigRefused(dir, text, key, choices);
  };
  expectRefused("learned_ransac_model: affine\n", "learned_ransac_model",
                "must be homography, fundamental or none, found 'affine'");
  expectRefused("learned_stereo_matcher: sgbm\n", "learned_stereo_matcher", "must be lightglue or klt, found 'sgbm'");
  expectRefused("learned_temporal_matcher: flow\n", "learned_temporal_matcher",
                "must be lightglue or klt, found 'flow'");
  expectRefused("learned_ransac_method: lmeds\n", "learned_ransac_method", "must be ransac or magsac, found 'lmeds'");
  expectRefused("superpoint_subpixel: softargmax\n", "superpoint_subpixel",
                "must be none, quadratic or corner, found 'softargmax'");
  expectRefused("superpoint_subpixel_window: 4\n", "superpoint_subpixel_window",
                "must be odd and within [3, 15] px, found 4");
  expectRefused("superpoint_subpixel_window: 17\n", "superpoint_subpixel_window", "found 17");
}

// The fallback threshold's two keys: read, and refused when the fallback lies above the first
// threshold (it would then be the threshold) or the count is negative.
TEST(LearnedTrackerConfig, FallbackThresholdKeysAreReadAndChecked) {
  const auto dir = test::scratchDir("learned_config_fallback");
  test::writeText(dir / "ok.yaml", "superpoint_min_keypoints: 120\nsuperpoint_keypoint_threshold_min: 0.001\n");
  const LearnedTrackerConfig ok = readLearnedTrackerConfig(YamlFile(dir / "ok.yaml"));
  EXPECT_EQ(ok.min_keypoints, 120);
  EXPECT_DOUBLE_EQ(ok.keypoint_threshold_min, 0.001);
  const auto expectRefused = [&](const std::string& text, const std::string& key, const std::string& why) {
    expectConfigRefused(dir, text, key, why);
  };
  expectRefused("superpoint_min_keypoints: 100\nsuperpoint_keypoint_threshold_min: 0.01\n",
                "superpoint_keypoint_threshold_min",
                "must not exceed superpoint_keypoint_threshold (0.005), found 0.01");
  expectRefused("superpoint_min_keypoints: -1\n", "superpoint_min_keypoints", "found -1");
}

}  // namespace
}  // namespace supervins

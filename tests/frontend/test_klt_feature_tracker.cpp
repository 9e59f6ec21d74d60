#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "supervins/camera/pinhole_radtan.h"
#include "supervins/common/error.h"
#include "supervins/frontend/klt_feature_tracker.h"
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

TEST(KltFeatureTracker, TracksFollowAKnownHomography) {
  const cv::Mat texture = test::makeTexture(kWidth, kHeight, 11);
  // A small rotation about the image centre, 2 % zoom and a shift: what a camera sees of a
  // plane between two frames.
  const double a = 2.0 * M_PI / 180.0;
  const double s = 1.02;
  const cv::Matx33d to_centre(1, 0, -376, 0, 1, -240, 0, 0, 1);
  const cv::Matx33d from_centre(1, 0, 376 + 6.3, 0, 1, 240 - 3.7, 0, 0, 1);
  const cv::Matx33d rotate_zoom(s * std::cos(a), -s * std::sin(a), 0, s * std::sin(a), s * std::cos(a), 0, 0, 0, 1);
  const cv::Matx33d H = from_centre * rotate_zoom * to_centre;

  KltFeatureTracker tracker(FrontendConfig{}, monoCameras());
  const FeatureFrame first = tracker.track({0, texture, {}});
  const FeatureFrame second = tracker.track({kFrameNs, test::warpByHomography(texture, H, texture.size()), {}});
  ASSERT_GE(first.observations.size(), 100U) << "the texture should give plenty of corners";

  const auto before = pixelsById(first, 0);
  const auto after = pixelsById(second, 0);
  std::vector<double> errors;
  for (const auto& [id, uv] : after) {
    const auto it = before.find(id);
    if (it == before.end()) continue;
    errors.push_back((uv - apply(H, it->second)).norm());
  }
  // Points that would land near the border or outside may be lost; most must survive.
  ASSERT_GE(errors.size(), 0.8 * before.size());
  std::sort(errors.begin(), errors.end());
  // KLT fits a translation to a window that the homography also rotates and scales (up to
  // about 0.5 px at the corners of a 21 px window); the fit averages that out, so the centre is
  // found to ~0.1 px. Anything beyond the flow-back limit (0.5 px) would be a wrong track.
  EXPECT_LT(errors[errors.size() / 2], 0.15);
  EXPECT_LT(errors.back(), 0.5);
  const auto& stats = tracker.lastStats();
  EXPECT_EQ(stats.tracked - stats.rejected_ransac - stats.dropped_by_mask, static_cast<int>(errors.size()));
}

TEST(KltFeatureTracker, IdsPersistNewOnesAreFreshAndTheLimitsHold) {
  const cv::Mat texture = test::makeTexture(kWidth + 200, kHeight, 12);
  FrontendConfig config;
  config.max_cnt = 120;
  config.min_dist = 25.0;
  KltFeatureTracker tracker(config, monoCameras());
  FeatureId largest_id = 0;
  std::map<FeatureId, int> seen_in;
  for (int k = 0; k < 8; ++k) {
    // The camera pans: 8 px a frame, so features leave on one side and new ones appear.
    const cv::Mat image = test::shifted(texture, -8.0 * k, 0.0, cv::Size(kWidth, kHeight));
    const FeatureFrame frame = tracker.track({k * kFrameNs, image, {}});
    const auto pixels = pixelsById(frame, 0);
    EXPECT_LE(pixels.size(), static_cast<std::size_t>(config.max_cnt));
    EXPECT_GE(pixels.size(), 100U);
    // Sorted by id, ids unique.
    for (std::size_t i = 1; i < frame.observations.size(); ++i)
      EXPECT_LT(frame.observations[i - 1].id, frame.observations[i].id);
    // Spread: no two closer than min_dist, less the rounding of disc centres and rasterisation.
    std::vector<Eigen::Vector2d> uv;
    for (const auto& [id, p] : pixels) uv.push_back(p);
    double closest = 1e9;
    for (std::size_t i = 0; i < uv.size(); ++i)
      for (std::size_t j = i + 1; j < uv.size(); ++j) closest = std::min(closest, (uv[i] - uv[j]).norm());
    EXPECT_GE(closest, config.min_dist - 1.5);
    // A new id is larger than every id before; a kept one moved by the pan.
    const auto& stats = tracker.lastStats();
    int new_ids = 0;
    for (const auto& [id, p] : pixels) {
      if (seen_in.count(id) == 0) {
        ++new_ids;
        if (k > 0) {
          EXPECT_GT(id, largest_id);
        }
      }
      seen_in[id] = k;
    }
    EXPECT_EQ(new_ids, stats.detected);
    for (const auto& [id, p] : pixels) largest_id = std::max(largest_id, id);
    if (k > 0) {
      EXPECT_GT(stats.tracked, 80);
    }
  }
  // Long tracks exist: many features were seen in all 8 frames.
  EXPECT_GT(std::count_if(seen_in.begin(), seen_in.end(), [](const auto& e) { return e.second == 7; }), 40);
}

TEST(KltFeatureTracker, VelocitiesAreTheNormalisedPlaneMotionPerSecond) {
  // Both frames are crops of a larger texture, so no reflected border enters the view.
  const cv::Mat texture = test::makeTexture(kWidth + 50, kHeight + 50, 13);
  KltFeatureTracker tracker(FrontendConfig{}, monoCameras());
  const FeatureFrame first = tracker.track({0, test::shifted(texture, -20.0, -20.0, cv::Size(kWidth, kHeight)), {}});
  for (const auto& o : first.observations) EXPECT_EQ(o.velocity, Eigen::Vector2d::Zero());
  const double shift_px = 4.0;
  const FeatureFrame second =
      tracker.track({kFrameNs, test::shifted(texture, shift_px - 20.0, -20.0, cv::Size(kWidth, kHeight)), {}});
  const double expected = shift_px / kFocal / toSeconds(kFrameNs);  // 0.174 / s
  int checked = 0;
  for (const auto& o : second.observations) {
    if (o.velocity.isZero()) continue;  // new this frame
    ++checked;
    // KLT's ~0.05 px error over 0.05 s is 0.05 / 460 / 0.05 = 0.002 / s.
    EXPECT_NEAR(o.velocity.x(), expected, 0.01);
    EXPECT_NEAR(o.velocity.y(), 0.0, 0.01);
    // And xy is the lifted pixel of this undistorted camera.
    EXPECT_NEAR(o.xy.x(), (o.uv.x() - 376.0) / kFocal, 1e-9);
  }
  EXPECT_GE(checked, 100);
}

// A scene of two depth layers seen by a camera moving sideways: the far layer shifts 2 px, two
// near boxes 12 px, all horizontally, which one fundamental matrix explains. A third box moves on
// its own, vertically: its tracks must be rejected by the RANSAC, the rest kept. The near boxes
// sit at the top and the bottom of the image: their parallax pins the epipole at infinity, so
// no other rigid motion explains the mover as well (with too little parallax an epipole inside
// the image would fit the mover within 1 px, and RANSAC could rightly keep it).
TEST(KltFeatureTracker, RansacRemovesAnIndependentlyMovingObject) {
  const cv::Mat far_texture = test::makeTexture(kWidth + 40, kHeight + 40, 21);
  const cv::Mat near_texture = test::makeTexture(260, 200, 22);
  const cv::Mat mover_texture = test::makeTexture(240, 240, 23);
  const std::vector<cv::Rect> near_boxes = {cv::Rect(40, 30, 200, 150), cv::Rect(40, 300, 200, 150)};
  const cv::Rect mover_box(480, 140, 200, 200);  // 11 % of the image: a minority for RANSAC

  // Each box's content moves inside a fixed window, so that its motion is exactly known away
  // from the box edges (which the checks below keep clear of).
  auto render = [&](double far_dx, double near_dx, double mover_dy) {
    cv::Mat image = test::shifted(far_texture, far_dx - 20.0, -20.0, cv::Size(kWidth, kHeight));
    for (const cv::Rect& box : near_boxes) {
      const cv::Mat near_layer = test::shifted(near_texture, near_dx - 20.0, -20.0, box.size());
      near_layer.copyTo(image(box));
    }
    const cv::Mat mover = test::shifted(mover_texture, -20.0, mover_dy - 20.0, mover_box.size());
    mover.copyTo(image(mover_box));
    return image;
  };
  FrontendConfig config;
  config.max_cnt = 300;
  config.min_dist = 12.0;
  KltFeatureTracker tracker(config, monoCameras());
  const FeatureFrame first = tracker.track({0, render(0.0, 0.0, 0.0), {}});
  const FeatureFrame second = tracker.track({kFrameNs, render(2.0, 12.0, 6.0), {}});

  const auto before = pixelsById(first, 0);
  const auto after = pixelsById(second, 0);
  // Inside a box by more than `margin` px (a KLT window's half side keeps edge effects out).
  auto inside = [](const cv::Rect& box, const Eigen::Vector2d& p, int margin) {
    return p.x() > box.x + margin && p.x() < box.x + box.width - margin && p.y() > box.y + margin &&
           p.y() < box.y + box.height - margin;
  };
  auto near_any_box = [&](const Eigen::Vector2d& p) {
    bool hit = inside(mover_box, p, -25);
    for (const cv::Rect& box : near_boxes) hit = hit || inside(box, p, -25);
    return hit;
  };
  int mover_features = 0;
  int mover_survivors = 0;
  int rigid_features = 0;
  int rigid_survivors = 0;
  for (const auto& [id, uv] : before) {
    const int survived = after.count(id) > 0 ? 1 : 0;
    if (inside(mover_box, uv, 15)) {
      ++mover_features;
      mover_survivors += survived;
      continue;
    }
    bool rigid = !near_any_box(uv) && inside(cv::Rect(0, 0, kWidth, kHeight), uv, 15);
    for (const cv::Rect& box : near_boxes) rigid = rigid || inside(box, uv, 15);
    if (!rigid) continue;
    ++rigid_features;
    rigid_survivors += survived;
  }
  ASSERT_GE(mover_features, 15) << "the moving box must hold features for the test to mean anything";
  ASSERT_GE(rigid_features, 60);
  // KLT itself follows the mover fine (its motion is a clean 6 px shift); only the two-view
  // geometry can tell these tracks are wrong.
  EXPECT_EQ(mover_survivors, 0) << mover_survivors << " of " << mover_features << " moving-object tracks kept";
  EXPECT_GE(tracker.lastStats().rejected_ransac, mover_features);
  EXPECT_GE(rigid_survivors, 0.9 * rigid_features) << rigid_survivors << " of " << rigid_features;
}

TEST(KltFeatureTracker, StereoMatchesFollowTheDisparityAndTheEpipolarTestRejectsOffsets) {
  // A fronto-parallel wall 4 m away seen by a rig with an 11 cm baseline: the right image is
  // the left one moved left by f b / Z = 460 * 0.11 / 4 = 12.65 px.
  const double disparity = kFocal * 0.11 / 4.0;
  const cv::Mat texture = test::makeTexture(kWidth + 40, kHeight, 31);
  const cv::Mat left = test::shifted(texture, 0.0, 0.0, cv::Size(kWidth, kHeight));
  const cv::Mat right = test::shifted(texture, -disparity, 0.0, cv::Size(kWidth, kHeight));

  KltFeatureTracker tracker(FrontendConfig{}, stereoCameras(0.11));
  const FeatureFrame frame = tracker.track({0, left, right});
  const auto l = pixelsById(frame, 0);
  const auto r = pixelsById(frame, 1);
  ASSERT_GE(l.size(), 100U);
  // Features near the left edge have no partner in the right image.
  EXPECT_GE(r.size(), 0.85 * l.size());
  EXPECT_EQ(static_cast<int>(r.size()), tracker.lastStats().stereo_matched);
  for (const auto& [id, uv] : r) {
    ASSERT_EQ(l.count(id), 1U);
    EXPECT_NEAR(uv.x(), l.at(id).x() - disparity, 0.2);
    EXPECT_NEAR(uv.y(), l.at(id).y(), 0.2);
  }
  // Observations sorted by (id, camera).
  for (std::size_t i = 1; i < frame.observations.size(); ++i) {
    const auto& p = frame.observations[i - 1];
    const auto& q = frame.observations[i];
    EXPECT_TRUE(p.id < q.id || (p.id == q.id && p.camera < q.camera));
  }

  // The same pair with the right image also 5 px lower: KLT finds the points, but every match
  // is 5 px off its epipolar line and must go.
  KltFeatureTracker offset_tracker(FrontendConfig{}, stereoCameras(0.11));
  const cv::Mat right_low = test::shifted(texture, -disparity, 5.0, cv::Size(kWidth, kHeight));
  const FeatureFrame offset_frame = offset_tracker.track({0, left, right_low});
  EXPECT_TRUE(pixelsById(offset_frame, 1).empty());
  EXPECT_GE(offset_tracker.lastStats().stereo_rejected, 80);
}

TEST(KltFeatureTracker, StereoRightVelocitiesComeFromTheRightImage) {
  const double disparity = 10.0;
  const cv::Mat texture = test::makeTexture(kWidth + 60, kHeight, 32);
  KltFeatureTracker tracker(FrontendConfig{}, stereoCameras(0.11));
  const cv::Size size(kWidth, kHeight);
  tracker.track({0, test::shifted(texture, 0.0, 0.0, size), test::shifted(texture, -disparity, 0.0, size)});
  const FeatureFrame second = tracker.track(
      {kFrameNs, test::shifted(texture, 3.0, 0.0, size), test::shifted(texture, 3.0 - disparity, 0.0, size)});
  const double expected = 3.0 / kFocal / toSeconds(kFrameNs);
  int checked = 0;
  for (const auto& o : second.observations) {
    if (o.camera != 1 || o.velocity.isZero()) continue;
    ++checked;
    EXPECT_NEAR(o.velocity.x(), expected, 0.01);
  }
  EXPECT_GE(checked, 80);
}

TEST(KltFeatureTracker, IsDeterministic) {
  const cv::Mat texture = test::makeTexture(kWidth + 100, kHeight + 20, 41);
  auto run = [&] {
    KltFeatureTracker tracker(FrontendConfig{}, monoCameras());
    std::vector<FeatureFrame> frames;
    for (int k = 0; k < 5; ++k)
      frames.push_back(
          tracker.track({k * kFrameNs, test::shifted(texture, -5.0 * k, -1.3 * k, cv::Size(kWidth, kHeight)), {}}));
    return frames;
  };
  const auto a = run();
  const auto b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].observations.size(), b[k].observations.size());
    for (std::size_t i = 0; i < a[k].observations.size(); ++i) {
      EXPECT_EQ(a[k].observations[i].id, b[k].observations[i].id);
      EXPECT_EQ(a[k].observations[i].uv, b[k].observations[i].uv);
    }
  }
}

TEST(KltFeatureTracker, BadImagesAndTimeStampsAreInputErrors) {
  KltFeatureTracker tracker(FrontendConfig{}, monoCameras());
  const cv::Mat good = test::makeTexture(kWidth, kHeight, 51);
  EXPECT_THROW(tracker.track({0, cv::Mat(), {}}), InputError);
  EXPECT_THROW(tracker.track({0, cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), {}}), InputError);
  EXPECT_THROW(tracker.track({0, cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(0)), {}}), InputError);
  tracker.track({kFrameNs, good, {}});
  EXPECT_THROW(tracker.track({kFrameNs, good, {}}), InputError);
  EXPECT_THROW(tracker.track({0, good, {}}), InputError);
  // A right image for a monocular tracker is a programming error, not bad data.
  EXPECT_THROW(tracker.track({2 * kFrameNs, good, good}), std::invalid_argument);
}

TEST(KltFeatureTracker, ABlankImageGivesNoFeaturesAndTrackingResumes) {
  KltFeatureTracker tracker(FrontendConfig{}, monoCameras());
  const cv::Mat texture = test::makeTexture(kWidth, kHeight, 52);
  EXPECT_GE(tracker.track({0, texture, {}}).observations.size(), 100U);
  EXPECT_TRUE(tracker.track({kFrameNs, cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(128)), {}}).observations.empty());
  EXPECT_GE(tracker.track({2 * kFrameNs, texture, {}}).observations.size(), 100U);
}

TEST(KltFeatureTracker, EqualizeTracksTheClaheImages) {
  // A dim, low-contrast pair (0..40 of 255) with the right camera darker still.
  const cv::Mat texture = test::makeTexture(kWidth + 40, kHeight, 61);
  cv::Mat left;
  cv::Mat right;
  test::shifted(texture, 0.0, 0.0, cv::Size(kWidth, kHeight)).convertTo(left, CV_8UC1, 40.0 / 255.0);
  test::shifted(texture, -10.0, 0.0, cv::Size(kWidth, kHeight)).convertTo(right, CV_8UC1, 30.0 / 255.0);
  FrontendConfig with_clahe;
  with_clahe.equalize = true;
  KltFeatureTracker equalizing(with_clahe, stereoCameras(0.11));
  const FeatureFrame a = equalizing.track({0, left, right});
  // Independently: VINS-Mono's CLAHE (clip 3, 8x8 tiles) applied by hand, then the plain tracker.
  const auto clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
  cv::Mat left_eq;
  cv::Mat right_eq;
  clahe->apply(left, left_eq);
  clahe->apply(right, right_eq);
  KltFeatureTracker plain(FrontendConfig{}, stereoCameras(0.11));
  const FeatureFrame b = plain.track({0, left_eq, right_eq});
  ASSERT_EQ(a.observations.size(), b.observations.size());
  ASSERT_GT(a.observations.size(), 100U);
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    EXPECT_EQ(a.observations[i].id, b.observations[i].id);
    EXPECT_EQ(a.observations[i].uv, b.observations[i].uv);
  }
}

TEST(KltFeatureTracker, AnchorRefinementKeepsOldTracksWhereTheyStarted) {
  FrontendConfig plain;
  plain.max_cnt = 120;
  FrontendConfig anchored = plain;
  anchored.klt_anchor_refine = true;
  KltFeatureTracker plain_tracker(plain, monoCameras());
  KltFeatureTracker anchored_tracker(anchored, monoCameras());
  const cv::Size size(kWidth, kHeight);
  const std::vector<double> drifting = test::errorsAfterPlaneFlight(plain_tracker, 30, size);
  int dropped = 0;
  const std::vector<double> refined = test::errorsAfterPlaneFlight(anchored_tracker, 30, size, &dropped);
  ASSERT_GE(drifting.size(), 60U);
  ASSERT_GE(refined.size(), 60U) << "the refinement must not drop tracks that are right";
  const double drift_median = drifting[drifting.size() / 2];
  const double refined_median = refined[refined.size() / 2];
  const double drift_p90 = drifting[drifting.size() * 9 / 10];
  const double refined_p90 = refined[refined.size() * 9 / 10];
  EXPECT_LT(refined_median, 0.5 * drift_median) << "median after 30 frames: " << refined_median << " px with, "
                                                << drift_median << " px without";
  EXPECT_LT(refined_p90, 0.5 * drift_p90) << "90th percentile: " << refined_p90 << " px with, " << drift_p90
                                          << " px without";
  EXPECT_LT(refined_median, 0.1);
  EXPECT_LT(dropped, 10) << "no track here changes its appearance beyond the affine warp";
}

TEST(KltFeatureTracker, InvalidConfigIsRejected) {
  FrontendConfig config;
  config.max_cnt = 0;
  EXPECT_THROW(KltFeatureTracker(config, monoCameras()), ConfigError);
  FrontendConfig even_window;
  even_window.klt_anchor_window = 20;
  EXPECT_THROW(KltFeatureTracker(even_window, monoCameras()), ConfigError);
  FrontendConfig no_shift;
  no_shift.klt_anchor_max_shift_px = 0.0;
  EXPECT_THROW(KltFeatureTracker(no_shift, monoCameras()), ConfigError);
  EXPECT_THROW(KltFeatureTracker(FrontendConfig{}, TrackerCameras{}), std::invalid_argument);
}

}  // namespace
}  // namespace supervins

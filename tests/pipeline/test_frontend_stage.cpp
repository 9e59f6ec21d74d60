#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/error.h"
#include "supervins/config/vins_config.h"
#include "supervins/pipeline/frontend_stage.h"
#include "supervins/pipeline/tracker_factory.h"
#include "support/test_support.h"

namespace supervins {
namespace {

constexpr const char* kClip = "data/real/kimera_micro_euroc_V1_01";

TrackerCameras camerasOf(const EurocDataset& d, bool stereo) {
  TrackerCameras c;
  c.cam0 = camera::makeCameraModel(d.cam0());
  if (stereo) {
    c.cam1 = camera::makeCameraModel(*d.cam1());
    c.T_cam0_cam1 = d.cam0().T_B_S.inverse() * d.cam1()->T_B_S;
  }
  return c;
}

TEST(FrontendStage, HandsOnEveryImuSampleBeforeItsFrameAndThrottlesToFreq) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  const std::size_t max_frames = 20;
  FrontendStage stage(dataset, {dataset.cam0()}, makeFeatureTracker("klt", FrontendConfig{}, camerasOf(dataset, false)),
                      /*stereo=*/false, /*freq=*/10.0, max_frames);
  std::vector<FrontendOutput> outputs;
  while (auto o = stage.next()) outputs.push_back(std::move(*o));
  ASSERT_EQ(outputs.size(), max_frames + 1);  // one per frame, then the flush
  EXPECT_FALSE(outputs.back().tracked);
  EXPECT_FALSE(outputs.back().frame.has_value());

  // The first frame only detects: exactly what goodFeaturesToTrack finds with VINS' settings.
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(dataset.loadImage(dataset.frames()[0].left, dataset.cam0()), corners, 150, 0.01, 30.0);
  ASSERT_GT(corners.size(), 30U);
  EXPECT_EQ(outputs[0].num_features, static_cast<int>(corners.size()));

  std::size_t forwarded = 0;
  std::size_t imu_count = 0;
  TimestampNs previous_frame_t = std::numeric_limits<TimestampNs>::min();
  for (std::size_t k = 0; k + 1 < outputs.size(); ++k) {
    const FrontendOutput& o = outputs[k];
    ASSERT_TRUE(o.tracked);
    EXPECT_EQ(o.t, dataset.frames()[k].t);
    for (const ImuSample& s : o.imu) {
      EXPECT_LE(s.t, o.t);
      EXPECT_GT(s.t, previous_frame_t);
    }
    imu_count += o.imu.size();
    previous_frame_t = o.t;
    if (o.frame) {
      ++forwarded;
      EXPECT_EQ(o.frame->t, o.t);
    }
    // The MAV stands still: tracks are kept and topped up, never fewer than at the start.
    EXPECT_GE(o.num_features, outputs[0].num_features) << "frame " << k;
  }
  // 20 Hz camera, freq 10: every other frame goes to the estimator.
  EXPECT_EQ(forwarded, max_frames / 2);
  // Every sample up to the last frame was handed on, in order, and the flush carries more.
  std::size_t expected = 0;
  for (const ImuSample& s : dataset.imu()) expected += s.t <= outputs[max_frames - 1].t ? 1 : 0;
  EXPECT_EQ(imu_count, expected);
  ASSERT_FALSE(outputs.back().imu.empty());
  EXPECT_GT(outputs.back().imu.front().t, outputs[max_frames - 1].t);
  EXPECT_FALSE(stage.next().has_value());
}

TEST(FrontendStage, StereoOnRealImagesMatchesWhatPlainKltFindsAndTheDepthsArePositive) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  const TrackerCameras cameras = camerasOf(dataset, true);
  FrontendStage stage(dataset, {dataset.cam0(), *dataset.cam1()}, makeFeatureTracker("klt", FrontendConfig{}, cameras),
                      /*stereo=*/true, 0.0, 10);
  const auto first = stage.next();
  ASSERT_TRUE(first && first->frame);

  // Reference: VINS-Fusion's stereo step written with plain OpenCV calls on the same corners
  // (left -> right, right -> left, kept when it returns within 0.5 px).
  const cv::Mat left = dataset.loadImage(dataset.frames()[0].left, dataset.cam0());
  const cv::Mat right = dataset.loadImage(*dataset.frames()[0].right, *dataset.cam1());
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(left, corners, 150, 0.01, 30.0);
  std::vector<cv::Point2f> in_right;
  std::vector<cv::Point2f> back;
  std::vector<std::uint8_t> forward_ok;
  std::vector<std::uint8_t> backward_ok;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(left, right, corners, in_right, forward_ok, error, cv::Size(21, 21), 3);
  cv::calcOpticalFlowPyrLK(right, left, in_right, back, backward_ok, error, cv::Size(21, 21), 3);
  int reference = 0;
  for (std::size_t i = 0; i < corners.size(); ++i)
    reference += forward_ok[i] && backward_ok[i] && cv::norm(back[i] - corners[i]) <= 0.5 ? 1 : 0;
  ASSERT_GT(reference, 10);
  // Ours runs the same steps on pre-built pyramids, then drops matches within 1 px of the border
  // or off the epipolar line: the same matches, less those two gates (a couple at most).
  const TrackingStats& stats = first->stats;
  EXPECT_LE(stats.stereo_matched, reference);
  EXPECT_GE(stats.stereo_matched + stats.stereo_rejected, reference - 2);

  // Every kept match triangulates in front of both cameras, within the Vicon room (< 20 m).
  const Eigen::Isometry3d T_r_l = cameras.T_cam0_cam1.inverse();
  const auto& obs = first->frame->observations;
  int checked = 0;
  for (std::size_t i = 0; i + 1 < obs.size(); ++i) {
    if (obs[i].id != obs[i + 1].id || obs[i + 1].camera != 1) continue;
    // Midpoint of the two rays: solve d_l * a - (R d_r * b + t) = 0 in least squares.
    const Eigen::Vector3d d_l = obs[i].xy.homogeneous();
    const Eigen::Vector3d d_r = cameras.T_cam0_cam1.rotation() * obs[i + 1].xy.homogeneous();
    Eigen::Matrix<double, 3, 2> A;
    A << d_l, -d_r;
    const Eigen::Vector2d depths = A.colPivHouseholderQr().solve(cameras.T_cam0_cam1.translation());
    const Eigen::Vector3d p_l = d_l * depths[0];
    EXPECT_GT(p_l.z(), 0.2) << "feature " << obs[i].id;
    EXPECT_LT(p_l.z(), 20.0) << "feature " << obs[i].id;
    EXPECT_GT((T_r_l * p_l).z(), 0.2) << "feature " << obs[i].id;
    ++checked;
  }
  EXPECT_EQ(checked, stats.stereo_matched);

  int frames = 1;
  while (auto o = stage.next()) {
    if (!o->tracked) break;
    ++frames;
    ASSERT_TRUE(o->frame.has_value());  // freq 0: every frame
    // A static start in a rigid room: the two-view RANSAC has little to remove (its 1 px
    // threshold is several sigma of KLT's error on a still image).
    EXPECT_LT(o->stats.rejected_ransac, 0.1 * std::max(o->stats.tracked, 1));
  }
  EXPECT_EQ(frames, 10);
}

TEST(FrontendStage, ImagesOfTheWrongSizeAreAnInputErrorNamingTheFile) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  CameraCalibration wrong = dataset.cam0();
  wrong.width = 640;
  FrontendStage stage(dataset, {wrong}, makeFeatureTracker("klt", FrontendConfig{}, camerasOf(dataset, false)), false,
                      0.0, 3);
  try {
    stage.next();
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(".png"), std::string::npos) << e.what();
  }
}

TEST(TrackerFactory, UnknownFrontEndIsAConfigError) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  EXPECT_THROW(makeFeatureTracker("orb", FrontendConfig{}, camerasOf(dataset, false)), ConfigError);
  EXPECT_EQ(makeFeatureTracker("klt", FrontendConfig{}, camerasOf(dataset, false))->name(), "klt");
}

}  // namespace
}  // namespace supervins

// LiveOdometry, the pipeline the ROS node pushes messages into: fed a dataset as fast as it can
// read, it gives the offline run's trajectory when nothing is dropped; with a short queue it
// drops frames instead of growing, and says how many; stereo pairs form from separate messages.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "supervins/config/vins_config.h"
#include "supervins/eval/trajectory_evaluation.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/pipeline/live_odometry.h"
#include "supervins/pipeline/vio_pipeline.h"
#include "support/test_support.h"

namespace supervins {
namespace {

constexpr const char* kClip = "data/real/kimera_micro_euroc_V1_01";

VinsConfig stereoConfig() {
  return readVinsConfig(test::sourceDir() / "config" / "euroc_stereo_imu.yaml");
}

/// Pushes the dataset's stream into `live` in time order, as a bag played at infinite rate, up
/// to 0.1 s of IMU after the last frame. (The clip's IMU goes on for 140 s after its 4.7 s of
/// images; pushed at once, those samples would overflow the IMU buffer while the worker still
/// processes the first frames, as a camera that stopped would.)
void feed(const EurocDataset& dataset, LiveOdometry& live, bool stereo) {
  const TimestampNs end = dataset.frames().back().t + 100'000'000;
  auto stream = dataset.stream();
  while (auto event = stream.next()) {
    if (const auto* imu = std::get_if<ImuSample>(&*event)) {
      if (imu->t <= end) live.addImu(*imu);
      continue;
    }
    const auto& frame = std::get<CameraFrameRef>(*event);
    live.addImage(0, frame.t, dataset.loadFrameImage(frame, 0, dataset.cam0()));
    if (stereo && frame.right) live.addImage(1, frame.t, dataset.loadFrameImage(frame, 1, *dataset.cam1()));
  }
}

TEST(LiveOdometry, WithoutDropsItGivesTheOfflineRunsTrajectory) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  const VinsConfig config = stereoConfig();
  PipelineOptions offline;
  offline.deterministic = true;
  offline.progress_interval_s = 0.0;
  const RunResult reference = runVioPipeline(dataset, config, offline);
  ASSERT_GE(reference.trajectory.size(), 85U);

  LiveOdometryOptions options;
  options.frame_queue_capacity = dataset.frames().size();  // room for every frame: nothing dropped
  options.unlimited_solve_time = true;
  options.progress_interval_s = 0.0;
  std::atomic<int> estimates{0};
  std::atomic<int> tracked_images{0};
  LiveOdometry live(
      config, options, [&](const LiveEstimate& e) { estimates += e.update.has_pose ? 1 : 0; },
      [&](TimestampNs, const cv::Mat& image) { tracked_images += image.type() == CV_8UC3 ? 1 : 0; });
  feed(dataset, live, true);
  live.finish();
  const LiveCounts c = live.counts();
  EXPECT_EQ(c.frames_queued, dataset.frames().size());
  EXPECT_EQ(c.frames_dropped, 0U);
  EXPECT_EQ(c.frames_processed, dataset.frames().size());
  EXPECT_EQ(c.images_unpaired, 0U);
  EXPECT_EQ(tracked_images.load(), static_cast<int>(dataset.frames().size()));
  const Trajectory trajectory = live.trajectory();
  EXPECT_EQ(estimates.load(), static_cast<int>(trajectory.size()));
  EXPECT_EQ(c.imu_overflow, 0U);
  // The same stages on the same frames and samples give the same poses, to the last bit: the IMU
  // arrives in other batches than the offline stream's (all received so far, against up to each
  // frame), which the estimator buffers either way.
  ASSERT_EQ(trajectory.size(), reference.trajectory.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    ASSERT_EQ(trajectory[i].t, reference.trajectory[i].t);
    worst = std::max(worst, (trajectory[i].p - reference.trajectory[i].p).norm());
    worst = std::max(worst, (trajectory[i].q.coeffs() - reference.trajectory[i].q.coeffs()).norm());
  }
  EXPECT_EQ(worst, 0.0) << "largest position [m] or quaternion difference " << worst;
}

// Loop closure in the node describes keyframes from the learned front end's own pass, as `run`
// does (issue 20: no second network run per keyframe); KLT has no network, so each keyframe is
// extracted.
TEST(LiveOdometry, LoopClosureDescribesKeyframesFromTheLearnedFrontEndsPass) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  for (const std::string frontend : {"superpoint", "klt"}) {
    SCOPED_TRACE(frontend);
    const VinsConfig config = readVinsConfig(
        test::sourceDir() / "config" /
        (frontend == "klt" ? "euroc_stereo_imu.yaml" : "euroc_stereo_imu_superpoint.yaml"));
    LiveOdometryOptions options;
    options.frontend = frontend;
    options.frame_queue_capacity = dataset.frames().size();
    options.unlimited_solve_time = true;
    options.progress_interval_s = 0.0;
    options.draw_tracks = false;
    options.loop_closure = true;
    // Every keyframe: the clip hovers, the default thinning would leave one or two.
    options.loop_thinning = {0.0, 0.0, 0.0};
    LiveOdometry live(config, options, {});
    feed(dataset, live, true);
    live.finish();
    const LiveCounts c = live.counts();
    const std::size_t described = c.loop_keyframes_from_frontend + c.loop_keyframes_extracted;
    EXPECT_GT(described, 3u);
    if (frontend == "klt") {
      EXPECT_EQ(c.loop_keyframes_from_frontend, 0u);
    } else {
      EXPECT_EQ(c.loop_keyframes_extracted, 0u) << c.loop_keyframes_from_frontend << " from the front end";
    }
    EXPECT_EQ(live.loopCorrectedTrajectory().size(), live.trajectory().size());
  }
}

TEST(LiveOdometry, AShortQueueDropsFramesInsteadOfGrowingAndCountsThem) {
  SUPERVINS_REQUIRE_SHARED(clip, kClip);
  const EurocDataset dataset(clip);
  LiveOdometryOptions options;
  options.frame_queue_capacity = 2;
  options.progress_interval_s = 0.0;
  LiveOdometry live(stereoConfig(), options, [](const LiveEstimate&) {});
  feed(dataset, live, true);  // far faster than 20 Hz: the worker falls behind at once
  live.finish();
  const LiveCounts c = live.counts();
  EXPECT_EQ(c.frames_queued, dataset.frames().size());
  EXPECT_GT(c.frames_dropped, 0U);
  EXPECT_EQ(c.frames_processed + c.frames_dropped, c.frames_queued);
  EXPECT_LE(c.max_frames_waiting, 2U);
  EXPECT_EQ(c.imu_overflow, 0U);  // the IMU is never dropped for the frames' sake
}

TEST(LiveOdometry, StereoPairsFormFromSeparateMessagesAndStrayImagesAreCounted) {
  const VinsConfig config = stereoConfig();
  LiveOdometryOptions options;
  options.frame_queue_capacity = 100;
  options.progress_interval_s = 0.0;
  LiveOdometry live(config, options, [](const LiveEstimate&) {});
  const cv::Mat image(config.cameras[0].height, config.cameras[0].width, CV_8UC1, cv::Scalar(128));
  const TimestampNs t0 = 1'000'000'000;
  // Right images arrive first and 0.3 ms late; frame 3's right image is missing; one right image
  // arrives alone between frames 5 and 6; one left image repeats a time stamp.
  for (int k = 0; k < 8; ++k) {
    const TimestampNs t = t0 + k * 50'000'000;
    if (k != 3) live.addImage(1, t + 300'000, image.clone());
    if (k == 5) live.addImage(1, t + 20'000'000, image.clone());
    live.addImage(0, t, image.clone());
    if (k == 6) live.addImage(0, t, image.clone());
  }
  live.finish();
  const LiveCounts c = live.counts();
  EXPECT_EQ(c.images_received[0], 9U);
  EXPECT_EQ(c.images_received[1], 8U);
  EXPECT_EQ(c.images_out_of_order, 1U);
  EXPECT_EQ(c.frames_queued, 7U);     // frames 0-2 and 4-7
  EXPECT_EQ(c.images_unpaired, 2U);   // frame 3's left, the stray right
  EXPECT_EQ(c.frames_processed, 7U);  // blank images track nothing, but they are processed
}

TEST(LiveOdometry, ImagesOfTheWrongSizeAreSkippedAndCounted) {
  VinsConfig config = stereoConfig();
  LiveOdometryOptions options;
  options.progress_interval_s = 0.0;
  config.estimator.num_cameras = 1;
  config.cameras.resize(1);
  LiveOdometry live(config, options, [](const LiveEstimate&) {});
  EXPECT_FALSE(live.isStereo());
  live.addImage(0, 1'000'000'000, cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
  live.addImage(0, 1'050'000'000, cv::Mat(480, 752, CV_16UC1, cv::Scalar(0)));
  live.finish();
  EXPECT_EQ(live.counts().images_bad, 2U);
  EXPECT_EQ(live.counts().frames_processed, 0U);
  EXPECT_FALSE(live.failed());
}

}  // namespace
}  // namespace supervins

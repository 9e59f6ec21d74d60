#include "supervins/pipeline/vio_pipeline.h"

#include <exception>
#include <thread>

#include <fmt/format.h>

#include "supervins/camera/camera_factory.h"
#include "supervins/common/error.h"
#include "supervins/pipeline/bounded_queue.h"
#include "supervins/pipeline/estimator_stage.h"
#include "supervins/pipeline/frontend_stage.h"
#include "supervins/pipeline/tracker_cameras.h"
#include "supervins/pipeline/tracker_factory.h"

namespace supervins {

TrackerCameras trackerCameras(const VinsConfig& config, bool stereo) {
  TrackerCameras cameras;
  cameras.cam0 = camera::makeCameraModel(config.cameras[0]);
  if (stereo) {
    cameras.cam1 = camera::makeCameraModel(config.cameras[1]);
    cameras.T_cam0_cam1 = config.estimator.T_body_cam[0].inverse() * config.estimator.T_body_cam[1];
  }
  return cameras;
}

namespace {

// Wall-clock solve budgets make the number of solver iterations depend on the machine's load,
// and with it the trajectory. A deterministic run is bounded by iteration counts only.
EstimatorConfig estimatorConfigFor(const EstimatorConfig& config, const PipelineOptions& options) {
  return options.deterministic ? config.withoutTimeBudgets() : config;
}

void runInOneThread(FrontendStage& frontend, EstimatorStage& estimator) {
  while (auto output = frontend.next()) estimator.consume(std::move(*output));
}

void runInTwoThreads(FrontendStage& frontend, EstimatorStage& estimator, std::size_t capacity) {
  BoundedQueue<FrontendOutput> queue(capacity);
  std::exception_ptr frontend_error;
  std::thread frontend_thread([&] {
    try {
      while (auto output = frontend.next()) {
        if (!queue.push(std::move(*output))) break;  // the estimator stopped
      }
    } catch (...) {
      frontend_error = std::current_exception();
    }
    queue.close();
  });
  try {
    while (auto output = queue.pop()) estimator.consume(std::move(*output));
  } catch (...) {
    queue.abandon();
    frontend_thread.join();
    throw;
  }
  frontend_thread.join();
  if (frontend_error) std::rethrow_exception(frontend_error);
}

}  // namespace

RunResult runVioPipeline(const DatasetSource& dataset, const VinsConfig& config, const PipelineOptions& options) {
  const bool stereo = config.estimator.num_cameras == 2;
  if (stereo && !dataset.isStereo())
    throw InputError(dataset.name(), 0, "stereo was asked for, but the dataset has no cam1");
  if (config.cameras.size() != static_cast<std::size_t>(config.estimator.num_cameras))
    throw ConfigError(config.path.string(), "num_of_cam", "one calibration per camera is required");

  const auto start = std::chrono::steady_clock::now();
  const TrackerCameras cameras = trackerCameras(config, stereo);
  std::unique_ptr<FeatureTracker> tracker = makeFeatureTracker(options.frontend, config.frontend, cameras);
  if (options.wrap_tracker) tracker = options.wrap_tracker(std::move(tracker), cameras);
  FrontendStage frontend(dataset, config.cameras, std::move(tracker), stereo, config.freq, options.max_frames);
  frontend.shareFrameFeatures(options.frame_features, options.frame_feature_keypoints);
  const std::size_t total =
      options.max_frames == 0 ? dataset.frames().size() : std::min(options.max_frames, dataset.frames().size());
  EstimatorStage estimator(estimatorConfigFor(config.estimator, options), options, total);

  if (options.deterministic) {
    runInOneThread(frontend, estimator);
  } else {
    runInTwoThreads(frontend, estimator, options.queue_capacity);
  }
  estimator.finish();

  RunResult result = std::move(estimator.result());
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.stereo = stereo;
  result.frontend = options.frontend;
  result.skipped.images_missing = dataset.missingImages();
  return result;
}

}  // namespace supervins

#pragma once
// One camera of the simulated rig: for an exposure centred at a simulation time it picks the
// number of sub-frames from the image motion during the exposure, renders them along the true
// motion with sub-pixel jitter, averages them, and develops the result through the sensor model.

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/camera/camera_model.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/sim/auto_exposure.h"
#include "supervins/sim/body_motion.h"
#include "supervins/sim/camera_rays.h"
#include "supervins/sim/image_formation.h"
#include "supervins/sim/lightmap.h"
#include "supervins/sim/renderer.h"

namespace supervins::sim {

class FrameRenderer {
 public:
  /// `camera_index` (0 or 1) keeps the noise of the two cameras independent.
  /// `lightmaps` (null: no lamps) must outlive it.
  FrameRenderer(const CameraCalibration& calibration, int camera_index, const BodyMotion& motion, const Scene& scene,
                const TextureLibrary& textures, const ImagingConfig& imaging, std::uint64_t seed, int threads,
                const SceneLightmaps* lightmaps = nullptr);

  /// Renders and develops the exposure centred at simulation time t (seconds); `frame_index`
  /// seeds the jitter and the noise. The returned image is valid until the next call.
  const cv::Mat& render(double t, std::uint64_t frame_index);
  /// The same with this frame's exposure time and gain (auto-exposure).
  const cv::Mat& render(double t, std::uint64_t frame_index, const ExposureSetting& setting);
  /// This frame's light levels (Renderer::setLightLevels).
  void setLightLevels(double ambient, std::span<const double> lamp_levels) {
    renderer_.setLightLevels(ambient, lamp_levels);
  }

  /// Depth [m] along the optical axis at every pixel centre, seen from cameraPose(t) (the
  /// exposure centre; 0 where nothing is hit), row-major; valid until the next call.
  const std::vector<float>& renderDepth(double t);

  /// The sub-frame count render() would use for the exposure centred at t.
  int subframeCount(double t) const { return subframeCount(t, imaging_.exposure_s); }
  int subframeCount(double t, double exposure_s) const;
  /// T_world_camera at simulation time t.
  Eigen::Isometry3d cameraPose(double t) const;

  const camera::CameraModel& model() const { return *model_; }
  const CameraRays& rays() const { return rays_; }
  const ImageFormation& formation() const { return formation_; }
  /// Mean radiance of the last render() (before the sensor model), row-major.
  const std::vector<float>& radiance() const { return radiance_; }
  int lastSubframes() const { return last_subframes_; }

 private:
  std::unique_ptr<camera::CameraModel> model_;
  Eigen::Isometry3d T_body_camera_;
  int camera_index_;
  const BodyMotion& motion_;
  const Scene& scene_;
  ImagingConfig imaging_;
  std::uint64_t seed_;
  CameraRays rays_;
  Renderer renderer_;
  ImageFormation formation_;
  std::vector<RenderSample> samples_;
  std::vector<float> radiance_;
  std::vector<float> scratch_;
  std::vector<float> depth_;
  cv::Mat image_;
  int last_subframes_ = 0;
};

}  // namespace supervins::sim

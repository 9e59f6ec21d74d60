#include "supervins/sim/frame_renderer.h"

#include <algorithm>
#include <cmath>

#include "supervins/camera/camera_factory.h"
#include "supervins/sim/counter_rng.h"

namespace supervins::sim {

namespace {

constexpr std::uint64_t kJitterStream = 6;

// The plastic constant's R2 sequence: consecutive points fill the unit square evenly, so the
// first k sub-frames of any exposure cover the pixel well.
constexpr double kR2a = 0.75487766624669276;
constexpr double kR2b = 0.56984029099805327;

double fraction(double x) {
  return x - std::floor(x);
}

}  // namespace

FrameRenderer::FrameRenderer(const CameraCalibration& calibration, int camera_index, const BodyMotion& motion,
                             const Scene& scene, const TextureLibrary& textures, const ImagingConfig& imaging,
                             std::uint64_t seed, int threads, const SceneLightmaps* lightmaps)
    : model_(camera::makeCameraModel(calibration)),
      T_body_camera_(calibration.T_B_S),
      camera_index_(camera_index),
      motion_(motion),
      scene_(scene),
      imaging_(imaging),
      seed_(seed),
      rays_(*model_),
      renderer_(scene, textures, RendererOptions{4.0f, threads}, lightmaps),
      formation_(imaging, rays_, threads) {}

Eigen::Isometry3d FrameRenderer::cameraPose(double t) const {
  return motion_.pose(t) * T_body_camera_;
}

int FrameRenderer::subframeCount(double t, double exposure_s) const {
  const int lo = imaging_.min_subframes;
  const int hi = imaging_.max_subframes;
  if (lo == hi) return lo;
  // Image motion of a 5 x 5 grid of scene points (found along the rays at mid-exposure) over
  // five instants of the exposure; the longest path decides.
  constexpr int kGrid = 5;
  constexpr int kInstants = 5;
  const Eigen::Isometry3d T_mid = cameraPose(t);
  Eigen::Isometry3d T_cw[kInstants];
  for (int k = 0; k < kInstants; ++k)
    T_cw[k] = cameraPose(t + exposure_s * (static_cast<double>(k) / (kInstants - 1) - 0.5)).inverse();
  double longest = 0.0;
  for (int gy = 0; gy < kGrid; ++gy) {
    for (int gx = 0; gx < kGrid; ++gx) {
      const Eigen::Vector2d uv((gx + 0.5) * model_->width() / kGrid, (gy + 0.5) * model_->height() / kGrid);
      const Eigen::Vector3d ray = T_mid.linear() * model_->unproject(uv);
      const auto hit = scene_.intersect(T_mid.translation(), ray);
      if (!hit) continue;
      const Eigen::Vector3d p_world = T_mid.translation() + hit->distance * ray.normalized();
      double length = 0.0;
      Eigen::Vector2d previous;
      bool have_previous = false;
      for (int k = 0; k < kInstants; ++k) {
        Eigen::Vector2d projected;
        if (!model_->project(T_cw[k] * p_world, projected, nullptr)) {
          have_previous = false;
          continue;
        }
        if (have_previous) length += (projected - previous).norm();
        previous = projected;
        have_previous = true;
      }
      longest = std::max(longest, length);
    }
  }
  const int needed = static_cast<int>(std::ceil(longest / imaging_.max_subframe_motion_px));
  return std::clamp(needed, lo, hi);
}

const std::vector<float>& FrameRenderer::renderDepth(double t) {
  renderer_.depth(rays_, cameraPose(t), depth_);
  return depth_;
}

const cv::Mat& FrameRenderer::render(double t, std::uint64_t frame_index) {
  return render(t, frame_index, ExposureSetting{imaging_.exposure_s, imaging_.gain});
}

const cv::Mat& FrameRenderer::render(double t, std::uint64_t frame_index, const ExposureSetting& setting) {
  const double exposure_s = setting.exposure_s;
  formation_.setExposure(exposure_s, setting.gain);
  const int count = subframeCount(t, exposure_s);
  last_subframes_ = count;
  samples_.resize(static_cast<std::size_t>(count));
  CounterRng rng(seed_, kJitterStream, frame_index);
  const double phase_u = rng.uniform();
  const double phase_v = rng.uniform();
  // Rolling shutter: each band of 16 rows is exposed around its own time, the rows read out
  // top to bottom over readout_s, centred on the stamp.
  const double readout = imaging_.rolling_shutter_readout_s;
  const int height = model_->height();
  const int bands = readout > 0.0 ? (height + CameraRays::kTileSize - 1) / CameraRays::kTileSize : 1;
  samples_.resize(static_cast<std::size_t>(bands) * static_cast<std::size_t>(count));
  for (int b = 0; b < bands; ++b) {
    double row_offset = 0.0;
    if (readout > 0.0) {
      const double first = b * CameraRays::kTileSize;
      const double rows = std::min(CameraRays::kTileSize, height - b * CameraRays::kTileSize);
      row_offset = readout * ((first + 0.5 * rows) / height - 0.5);
    }
    for (int k = 0; k < count; ++k) {
      // Stratified in time: the centres of `count` equal slices of the exposure.
      const double offset = row_offset + exposure_s * ((k + 0.5) / count - 0.5);
      RenderSample& s = samples_[static_cast<std::size_t>(b * count + k)];
      s.T_world_camera = cameraPose(t + offset);
      s.jitter_phase = Eigen::Vector2f(static_cast<float>(fraction(phase_u + k * kR2a)),
                                       static_cast<float>(fraction(phase_v + k * kR2b)));
    }
  }
  renderer_.render(rays_, samples_, static_cast<std::size_t>(bands), radiance_, imaging_.jitter);
  formation_.develop(radiance_, seed_, 2 * frame_index + static_cast<std::uint64_t>(camera_index_), image_, scratch_);
  return image_;
}

}  // namespace supervins::sim

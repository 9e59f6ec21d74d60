#include "supervins/sim/image_formation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "supervins/sim/counter_rng.h"

namespace supervins::sim {

namespace {

// Above this mean the Poisson law is a Gaussian to better than its own sampling noise
// (skewness 1/sqrt(mean) < 0.03), and one normal draw replaces the rejection sampler.
constexpr double kGaussianShotNoiseAbove = 1000.0;

}  // namespace

ImageFormation::ImageFormation(const ImagingConfig& config, const CameraRays& rays, int threads)
    : config_(config), width_(rays.width()), height_(rays.height()), threads_(threads) {
  if (!(config.exposure_s > 0.0)) throw std::invalid_argument("exposure must be positive");
  if (!(config.gamma > 0.0)) throw std::invalid_argument("gamma must be positive");
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  vignetting_.assign(n, 0.0);
  for (std::size_t i = 0; i < rays.image_index.size(); ++i) {
    const double cos_theta = 1.0 / rays.ray_length[i];
    vignetting_[rays.image_index[i]] = std::pow(cos_theta, config.vignetting_power);
  }
  setExposure(config.exposure_s, config.gain);
}

void ImageFormation::setExposure(double exposure_s, double gain) {
  if (!(exposure_s > 0.0)) throw std::invalid_argument("exposure must be positive");
  if (!(gain > 0.0)) throw std::invalid_argument("gain must be positive");
  if (exposure_s == exposure_s_ && gain == gain_ && !electrons_per_radiance_.empty()) return;
  exposure_s_ = exposure_s;
  gain_ = gain;
  const double scale = config_.sensor.electrons_per_radiance_second * exposure_s * config_.illumination;
  electrons_per_radiance_.resize(vignetting_.size());
  for (std::size_t i = 0; i < vignetting_.size(); ++i)
    electrons_per_radiance_[i] = static_cast<float>(scale * vignetting_[i]);
}

double ImageFormation::expectedElectrons(float radiance, std::size_t pixel) const {
  return static_cast<double>(radiance) * electrons_per_radiance_[pixel];
}

double ImageFormation::toDn(double electrons) const {
  return std::min(electrons, config_.sensor.full_well_electrons) * gain_ / config_.sensor.electrons_per_dn;
}

void ImageFormation::develop(const std::vector<float>& radiance, std::uint64_t seed, std::uint64_t image_index,
                             cv::Mat& image, std::vector<float>& scratch) const {
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (radiance.size() != n) throw std::invalid_argument("ImageFormation::develop: radiance has the wrong size");
  image.create(height_, width_, CV_8UC1);
  const float* source = radiance.data();
  if (config_.optics_blur_sigma_px > 0.0) {
    scratch.resize(n);
    const cv::Mat in(height_, width_, CV_32F, const_cast<float*>(radiance.data()));
    cv::Mat blurred(height_, width_, CV_32F, scratch.data());
    cv::GaussianBlur(in, blurred, cv::Size(0, 0), config_.optics_blur_sigma_px, config_.optics_blur_sigma_px,
                     cv::BORDER_REFLECT);
    source = scratch.data();
  }
  const double dn_per_electron = gain_ / config_.sensor.electrons_per_dn;
  const double full_well = config_.sensor.full_well_electrons;
  const double read_noise = config_.sensor.read_noise_electrons;
  const double inverse_gamma = 1.0 / config_.gamma;
  const bool linear = config_.gamma == 1.0;
  const bool noise = config_.noise;
  const std::uint64_t first_pixel = image_index * static_cast<std::uint64_t>(n);
  const int rows = height_;
  const int cols = width_;
  // Rows are independent and every pixel has its own generator: any thread count gives the
  // same bytes.
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (int r = 0; r < rows; ++r) {
    auto* out = image.ptr<std::uint8_t>(r);
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
      const double mean = std::max(0.0, static_cast<double>(source[i]) * electrons_per_radiance_[i]);
      double electrons = mean;
      if (noise) {
        CounterRng rng(seed, RandomStream::kImageNoise, first_pixel + i);
        if (mean < kGaussianShotNoiseAbove)
          electrons = static_cast<double>(rng.poisson(mean)) + read_noise * rng.normal();
        else
          electrons = mean + std::sqrt(mean + read_noise * read_noise) * rng.normal();
      }
      electrons = std::clamp(electrons, 0.0, full_well);
      double dn = std::min(electrons * dn_per_electron, 255.0);
      if (!linear) dn = 255.0 * std::pow(dn / 255.0, inverse_gamma);
      out[c] = static_cast<std::uint8_t>(std::lround(dn));
    }
  }
}

}  // namespace supervins::sim

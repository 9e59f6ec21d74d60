#pragma once
// From scene radiance to an 8-bit image, the way a CMOS sensor does it:
//   optics blur -> vignetting -> electrons = radiance x illumination x exposure x flux
//   -> Poisson shot noise -> Gaussian read noise -> full-well clip -> x gain / (e-/DN)
//   -> gamma -> 8-bit quantisation (rounding, clipped to 0..255).
// Low light therefore has the noise of a real sensor at low light: few electrons, so the
// relative shot noise grows as 1/sqrt(electrons), and the gain that restores the brightness
// amplifies shot and read noise alike.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/sim/auto_exposure.h"
#include "supervins/sim/camera_rays.h"

namespace supervins::sim {

struct SensorConfig {
  /// Electrons per second collected by a pixel looking along the optical axis at a surface of
  /// radiance 1 (a white surface facing the light) under illumination 1. With the default
  /// exposure (3 ms) that is 6000 e-, i.e. 400 DN at gain 1: the scenes' typical radiance of
  /// 0.2-0.3 then gives images of 80-120 DN mean, like EuRoC's (V1_01 averages 145 DN).
  double electrons_per_radiance_second = 2.0e6;
  /// Conversion at gain 1 [e-/DN]; 255 DN is then 3825 e-.
  double electrons_per_dn = 15.0;
  double full_well_electrons = 10000.0;
  /// Std of the Gaussian read noise [e-] (a typical global-shutter CMOS is 5-15 e-).
  double read_noise_electrons = 8.0;
};

struct ImagingConfig {
  double exposure_s = 0.003;  ///< exposure time; sub-frames span it, centred on the stamp
  double illumination = 1.0;  ///< scene light level (0.1 = 10 % light)
  double gain = 1.0;          ///< analog gain
  double gamma = 1.0;         ///< output = 255 (linear / 255)^(1 / gamma); 1 = linear
  /// Relative illumination cos(theta)^n of the off-axis angle theta (n = 4 is the natural
  /// cos^4 law of a thin lens; wide-angle lenses like EuRoC's fall off less).
  double vignetting_power = 2.0;
  double optics_blur_sigma_px = 0.4;  ///< std of a Gaussian lens blur; 0 disables it
  bool noise = true;                  ///< false: expected values, rounded (for tests)
  /// Sub-frames per exposure: enough that the image moves at most max_subframe_motion_px
  /// between consecutive sub-frames, within [min_subframes, max_subframes].
  int min_subframes = 2;
  int max_subframes = 32;
  double max_subframe_motion_px = 1.0;
  /// Jitter each sub-frame's rays within the pixel (anti-aliased edges).
  bool jitter = true;
  /// Rolling shutter: rows are read out top to bottom over this time, each exposed around its
  /// own instant (centred on the stamp), in bands of 16 rows. 0 (the default): a global
  /// shutter, as EuRoC's MT9V034; phone cameras read out in 10-30 ms.
  double rolling_shutter_readout_s = 0.0;
  SensorConfig sensor;
  /// Off by default: exposure_s and gain hold for the whole sequence. On, they are the
  /// starting point of the controller.
  AutoExposureConfig auto_exposure;
};

class ImageFormation {
 public:
  ImageFormation(const ImagingConfig& config, const CameraRays& rays, int threads = 2);

  /// Develops a radiance image (row-major, width x height) into `image` (CV_8UC1). The noise
  /// is a pure function of (seed, image_index, pixel). `scratch` is reused between calls.
  void develop(const std::vector<float>& radiance, std::uint64_t seed, std::uint64_t image_index, cv::Mat& image,
               std::vector<float>& scratch) const;

  /// The exposure time and analog gain of the next develop() calls (auto-exposure changes them
  /// per frame; the constructor starts from the configured ones).
  void setExposure(double exposure_s, double gain);
  double exposure() const { return exposure_s_; }
  double gain() const { return gain_; }

  /// Expected electrons of a pixel (before noise), for tests of the noise statistics.
  double expectedElectrons(float radiance, std::size_t pixel) const;
  /// Expected DN for a given electron count, without quantisation.
  double toDn(double electrons) const;

 private:
  ImagingConfig config_;
  int width_, height_;
  int threads_;
  double exposure_s_ = 0.0, gain_ = 1.0;
  std::vector<double> vignetting_;             ///< cos(theta)^n per pixel
  std::vector<float> electrons_per_radiance_;  ///< flux x exposure x illumination x vignetting
};

}  // namespace supervins::sim

#pragma once
// Pyramidal Lucas-Kanade point tracking with a forward-backward consistency check, on
// pre-built pyramids (VINS-Fusion's `flow_back`): a point is kept only when tracking it back
// from the new image lands within `max_backward_error_px` of where it started. This removes most
// of the drifting and occlusion-boundary tracks that plain KLT accepts.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "supervins/features/image_pyramid.h"

namespace supervins::features {

struct KltOptions {
  /// Square search window [px] at every pyramid level (VINS-Fusion: 21).
  int window = 21;
  /// Pyramid levels above the base for the forward pass (VINS-Fusion: 3).
  int max_level = 3;
  /// Stop after this many iterations or when the update is below `epsilon` px (OpenCV's default
  /// criteria, which VINS-Fusion uses).
  int max_iterations = 30;
  double epsilon = 0.01;
  /// Run the backward pass and reject points that do not return (VINS-Fusion's `flow_back`).
  bool backward_check = true;
  /// Largest forward-backward distance [px] a kept point may have (VINS-Fusion: 0.5).
  double max_backward_error_px = 0.5;
  /// Pyramid levels for the backward pass. It starts from the original position as a guess,
  /// so fewer levels suffice (VINS-Fusion: 1 between frames; 3 for left-to-right stereo, where
  /// there is no guess).
  int backward_max_level = 1;
  /// Start the backward pass from the original positions (true) or from the tracked ones.
  bool backward_from_original = true;
  /// Points closer than this to the image border [px] are dropped: KLT is unreliable there
  /// (VINS-Fusion: 1).
  double border_px = 1.0;
};

class PyramidalKlt {
 public:
  explicit PyramidalKlt(const KltOptions& options = {}) : options_(options) {}

  const KltOptions& options() const { return options_; }

  /// Tracks `from_points` from the image of `from` into the image of `to`. On return
  /// `to_points` has one entry per input point and `status[i]` is 1 when point i was tracked,
  /// passed the backward check and lies inside the image. `to_points` may hold an initial
  /// guess when `use_initial_guess` is set (it must then have the same size as `from_points`).
  void track(const ImagePyramid& from, const ImagePyramid& to, const std::vector<cv::Point2f>& from_points,
             std::vector<cv::Point2f>& to_points, std::vector<std::uint8_t>& status, bool use_initial_guess = false);

 private:
  KltOptions options_;
  // Scratch buffers reused across calls.
  std::vector<float> error_;
  std::vector<cv::Point2f> back_points_;
  std::vector<std::uint8_t> back_status_;
};

}  // namespace supervins::features

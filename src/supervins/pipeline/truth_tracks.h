#pragma once
// A diagnostic front end (issue 21): another tracker's tracks with their pixels replaced by the
// truth. It keeps everything the wrapped tracker decided (which features exist, their ids, when
// a track starts and ends, which have a cam1 match) and changes only where each observation
// lies: a track's first cam0 observation is back-projected with the simulator's depth image to a
// 3-D point, and every later observation (and every cam1 one) becomes that point's true
// projection plus white Gaussian noise. So a run with it tells how much of the estimate's error
// comes from the front end's measurement errors (their size and their correlation over a track's
// life) and how much from the estimator, on the very same track structure.
//
// Needs a sequence written by `supervins sim --depth` (mav0/camN/depth/: 16-bit millimetre
// depth per pixel and the camera's true pose per image; docs/simulator.md). A track whose first
// observation is not on a smooth surface (its 3x3 depth neighbourhood spreads by more than 2 %,
// or has no depth) is dropped; so is the rest of a track from its first observation where the
// point is hidden (the depth image there disagrees with the point's depth by more than 3 %) or
// out of the image: the same rules as bench/track_accuracy.py. The control run
// (`replace_pixels` off) drops and cuts the same tracks and leaves the pixels as they were.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "supervins/frontend/feature_tracker.h"

namespace supervins {

struct TruthTrackOptions {
  /// Standard deviation of the white noise added to each coordinate of a true projection [px].
  double noise_px = 0.0;
  /// Seed of the noise (the run stays deterministic).
  std::uint32_t seed = 1;
  /// false: the control run. Drop and cut the same tracks, but keep the wrapped tracker's
  /// pixels, so that what the truth changes is told from what dropping those tracks changes.
  bool replace_pixels = true;
};

/// What the truth changed over a run (for the log and tests).
struct TruthTrackStats {
  std::uint64_t observations = 0;        ///< observations passed on, both cameras
  std::uint64_t tracks_started = 0;      ///< tracks with a 3-D point from the depth image
  std::uint64_t tracks_off_surface = 0;  ///< tracks dropped at their start (depth edge, no depth)
  std::uint64_t tracks_hidden = 0;       ///< tracks cut where their point was hidden or left the image
  std::uint64_t cam1_dropped = 0;        ///< cam1 observations dropped (hidden in cam1)
  double correction_sum_px = 0.0;        ///< sum of |truth - wrapped tracker's pixel| over cam0 observations
  std::uint64_t corrected = 0;           ///< cam0 observations in that sum
  double meanCorrectionPx() const { return corrected > 0 ? correction_sum_px / static_cast<double>(corrected) : 0.0; }
  /// The same split by the observation's track age (frames since the track's first cam0
  /// observation): young = 1-2, old = kOldTrackAge or more. KLT's error growing with age (issue
  /// 21) shows as old >> young.
  static constexpr int kOldTrackAge = 15;
  double young_sum_px = 0.0, old_sum_px = 0.0;
  std::uint64_t young = 0, old = 0;
  double meanYoungPx() const { return young > 0 ? young_sum_px / static_cast<double>(young) : 0.0; }
  double meanOldPx() const { return old > 0 ? old_sum_px / static_cast<double>(old) : 0.0; }
};

class TruthTrackTracker : public FeatureTracker {
 public:
  /// `mav0` is the sequence's mav0 folder. Throws InputError naming the file when a depth list
  /// is missing or malformed.
  TruthTrackTracker(std::unique_ptr<FeatureTracker> inner, const TrackerCameras& cameras,
                    const std::filesystem::path& mav0, const TruthTrackOptions& options);
  /// Logs truthStats() (spdlog info).
  ~TruthTrackTracker() override;

  std::string name() const override { return inner_->name() + "+truth"; }
  /// Throws InputError when the image's time stamp has no depth image.
  FeatureFrame track(const StereoImages& images) override;
  const TrackingStats& lastStats() const override { return inner_->lastStats(); }
  bool keepFrameFeatures(int max_keypoints) override { return inner_->keepFrameFeatures(max_keypoints); }
  const FrameFeatures* frameFeatures() const override { return inner_->frameFeatures(); }

  const TruthTrackStats& truthStats() const { return stats_; }

 private:
  struct DepthView {
    std::filesystem::path image;
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  };
  struct Track {
    bool alive = false;
    int age = -1;  // frames since the first cam0 observation, counted at each cam0 observation
    Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  };

  static std::unordered_map<TimestampNs, DepthView> readDepthList(const std::filesystem::path& camera_dir);
  const DepthView& viewAt(int camera, TimestampNs t) const;
  /// Loads the camera's depth image of time t into depth_[camera] (metres).
  void loadDepth(int camera, const DepthView& view);
  /// The true pixel of p_world in the camera, when it is in the image and visible there.
  bool visiblePixel(int camera, const DepthView& view, const Eigen::Vector3d& p_world, Eigen::Vector2d& uv) const;

  std::unique_ptr<FeatureTracker> inner_;
  TrackerCameras cameras_;
  TruthTrackOptions options_;
  std::vector<std::unordered_map<TimestampNs, DepthView>> views_;  // per camera
  std::vector<cv::Mat> depth_;                                     // per camera, CV_32F metres
  cv::Mat raw_;
  std::unordered_map<FeatureId, Track> tracks_;  // one entry per track of the run (a diagnostic)
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  TruthTrackStats stats_;
};

}  // namespace supervins

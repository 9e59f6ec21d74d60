#pragma once
// The classical front end, as in VINS-Fusion: Shi-Tomasi corners kept min_dist apart, tracked
// frame to frame with pyramidal KLT and a backward check, cleaned by fundamental-matrix RANSAC
// on undistorted points, and, in stereo, found in the right image by left-to-right KLT with a
// right-to-left check and an epipolar test against the calibration.
//
// All per-frame buffers (pyramids, point lists, masks) are members and are reused, so a frame
// allocates only the FeatureFrame it returns.

#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "supervins/features/fundamental_ransac.h"
#include "supervins/features/image_pyramid.h"
#include "supervins/features/pyramidal_klt.h"
#include "supervins/features/shi_tomasi_detector.h"
#include "supervins/features/spread_mask.h"
#include "supervins/features/stereo_epipolar_check.h"
#include "supervins/frontend/anchored_tracks.h"
#include "supervins/frontend/feature_tracker.h"
#include "supervins/frontend/frontend_config.h"

namespace supervins {

class KltFeatureTracker final : public FeatureTracker {
 public:
  /// Throws ConfigError for an invalid config, std::invalid_argument for a missing cam0.
  KltFeatureTracker(const FrontendConfig& config, TrackerCameras cameras);

  std::string name() const override { return "klt"; }
  FeatureFrame track(const StereoImages& images) override;
  const TrackingStats& lastStats() const override { return stats_; }

 private:
  void checkImage(const cv::Mat& image, const camera::CameraModel& camera, const char* which) const;
  /// The image the tracker works on: `image` itself, or its equalised copy in `buffer`.
  const cv::Mat& prepare(const cv::Mat& image, cv::Mat& buffer) const;
  void trackFromPreviousFrame(const cv::Mat& image);
  /// Keeps the tracks whose flag is set, in all the per-track arrays (pixels, ids, lengths, xy).
  void keepTracks(const std::vector<std::uint8_t>& keep);
  /// Refines and drops in status_ (KLT's flags, before the tracks are filtered).
  void refineAgainstAnchors(const cv::Mat& image);
  void rejectWithRansac();
  void applySpreadMask();
  void detectNewFeatures(const cv::Mat& image);
  void matchRight(const cv::Mat& right_image);
  FeatureFrame makeFrame(TimestampNs t, double dt) const;

  FrontendConfig config_;
  TrackerCameras cameras_;
  features::PyramidalKlt temporal_klt_;
  features::PyramidalKlt stereo_klt_;
  features::ShiTomasiDetector detector_;
  features::SpreadMask spread_mask_;
  features::FundamentalRansac ransac_;
  std::optional<features::StereoEpipolarCheck> epipolar_check_;
  std::optional<frontend_detail::AnchoredTracks> anchors_;  // set when klt_anchor_refine

  FeatureId next_id_ = 0;
  std::optional<TimestampNs> previous_t_;
  TrackingStats stats_;

  cv::Ptr<cv::CLAHE> clahe_;  // null unless config.equalize
  cv::Mat equalized_left_;
  cv::Mat equalized_right_;

  features::ImagePyramid previous_pyramid_;
  features::ImagePyramid current_pyramid_;
  features::ImagePyramid right_pyramid_;

  // The current features, in parallel arrays sorted by id (tracked ones keep their order,
  // new ones are appended with larger ids).
  std::vector<FeatureId> ids_;
  std::vector<int> track_lengths_;
  std::vector<cv::Point2f> points_;
  std::vector<Eigen::Vector2d> xy_;
  /// Each feature's position on the normalised plane in the previous frame (tracked ones only).
  std::vector<Eigen::Vector2d> previous_xy_;

  // Right-image matches of the current features (parallel to ids_), and the previous frame's
  // right observations by id, for their velocities.
  std::vector<cv::Point2f> right_points_;
  std::vector<std::uint8_t> right_status_;
  std::vector<Eigen::Vector2d> right_xy_;
  std::vector<FeatureId> previous_right_ids_;
  std::vector<Eigen::Vector2d> previous_right_xy_;

  // Scratch.
  std::vector<cv::Point2f> tracked_points_;
  std::vector<std::uint8_t> status_;
};

}  // namespace supervins

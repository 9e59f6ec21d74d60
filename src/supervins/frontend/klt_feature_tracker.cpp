#include "supervins/frontend/klt_feature_tracker.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/frontend/klt_options.h"
#include "supervins/frontend/stereo_klt_match.h"
#include "supervins/frontend/track_arrays.h"

namespace supervins {

namespace {

using frontend_detail::keepFlagged;
using frontend_detail::matchRightByKlt;
using frontend_detail::stereoKltOptions;
using frontend_detail::temporalKltOptions;
using frontend_detail::toEigen;

}  // namespace

KltFeatureTracker::KltFeatureTracker(const FrontendConfig& config, TrackerCameras cameras)
    : config_(config),
      cameras_(std::move(cameras)),
      temporal_klt_(temporalKltOptions(config)),
      stereo_klt_(stereoKltOptions(config)),
      detector_(features::ShiTomasiOptions{config.shi_tomasi_quality, 3}),
      ransac_(features::FundamentalRansacOptions{config.f_threshold, config.virtual_focal_px, 0.99}) {
  config_.validate();
  if (!cameras_.cam0) throw std::invalid_argument("KltFeatureTracker: cam0 is required");
  if (cameras_.cam1 && config_.stereo_epipolar_threshold_px > 0.0)
    epipolar_check_.emplace(cameras_.T_cam0_cam1, config_.stereo_epipolar_threshold_px, config_.virtual_focal_px);
  if (config_.equalize) clahe_ = cv::createCLAHE(3.0, cv::Size(8, 8));
  if (config_.klt_anchor_refine) anchors_.emplace(config_);
}

const cv::Mat& KltFeatureTracker::prepare(const cv::Mat& image, cv::Mat& buffer) const {
  if (!clahe_) return image;
  clahe_->apply(image, buffer);  // `buffer` keeps its allocation from frame to frame
  return buffer;
}

void KltFeatureTracker::checkImage(const cv::Mat& image, const camera::CameraModel& camera, const char* which) const {
  if (image.empty()) throw InputError(fmt::format("front end: the {} image is empty", which));
  if (image.type() != CV_8UC1)
    throw InputError(
        fmt::format("front end: the {} image must be 8-bit grey, found OpenCV type {}", which, image.type()));
  if (image.cols != camera.width() || image.rows != camera.height())
    throw InputError(fmt::format("front end: the {} image is {}x{}, the calibration says {}x{}", which, image.cols,
                                 image.rows, camera.width(), camera.height()));
}

FeatureFrame KltFeatureTracker::track(const StereoImages& images) {
  checkImage(images.left, *cameras_.cam0, "left");
  const bool stereo = !images.right.empty();
  if (stereo && !cameras_.cam1)
    throw std::invalid_argument("KltFeatureTracker: a right image was given to a monocular tracker");
  if (stereo) checkImage(images.right, *cameras_.cam1, "right");
  if (previous_t_ && images.t <= *previous_t_)
    throw InputError(fmt::format("front end: frame time stamp {} is not after the previous one ({})",
                                 formatSeconds(images.t), formatSeconds(*previous_t_)));
  const double dt = previous_t_ ? toSeconds(images.t - *previous_t_) : 0.0;

  stats_ = TrackingStats{};
  const cv::Mat& left = prepare(images.left, equalized_left_);
  current_pyramid_.build(left, config_.klt_window, config_.klt_levels);
  trackFromPreviousFrame(left);
  rejectWithRansac();
  for (int& length : track_lengths_) ++length;
  applySpreadMask();
  detectNewFeatures(left);
  if (anchors_) anchors_->addMissing(left, ids_, points_);
  if (stereo) {
    matchRight(prepare(images.right, equalized_right_));
  } else {
    right_status_.assign(ids_.size(), 0);
  }

  FeatureFrame frame = makeFrame(images.t, dt);

  // This frame becomes the previous one.
  std::swap(previous_pyramid_, current_pyramid_);
  previous_t_ = images.t;
  previous_xy_ = xy_;
  previous_right_ids_.clear();
  previous_right_xy_.clear();
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    if (!right_status_[i]) continue;
    previous_right_ids_.push_back(ids_[i]);
    previous_right_xy_.push_back(right_xy_[i]);
  }
  return frame;
}

void KltFeatureTracker::trackFromPreviousFrame(const cv::Mat& image) {
  if (points_.empty() || previous_pyramid_.empty()) {
    points_.clear();
    ids_.clear();
    track_lengths_.clear();
    previous_xy_.clear();
    xy_.clear();
    return;
  }
  temporal_klt_.track(previous_pyramid_, current_pyramid_, points_, tracked_points_, status_);
  std::swap(points_, tracked_points_);
  stats_.tracked = static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
  // The anchor refinement moves and drops in the same flags, so the tracks are filtered and
  // lifted to the normalised plane once.
  if (anchors_) refineAgainstAnchors(image);
  keepFlagged(points_, status_);
  keepFlagged(ids_, status_);
  keepFlagged(track_lengths_, status_);
  keepFlagged(previous_xy_, status_);
  xy_.resize(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i) xy_[i] = cameras_.cam0->liftToNormalizedPlane(toEigen(points_[i]));
}

void KltFeatureTracker::keepTracks(const std::vector<std::uint8_t>& keep) {
  keepFlagged(points_, keep);
  keepFlagged(ids_, keep);
  keepFlagged(track_lengths_, keep);
  keepFlagged(previous_xy_, keep);
  keepFlagged(xy_, keep);
}

void KltFeatureTracker::refineAgainstAnchors(const cv::Mat& image) {
  // status_ holds KLT's flags for every previous track; the refiner skips the lost ones.
  stats_.refined_anchor = anchors_->refine(image, ids_, points_, status_);
  // A point refined to within the border KLT keeps clear of is dropped, as KLT drops it there.
  const float border = static_cast<float>(temporal_klt_.options().border_px);
  const float max_x = static_cast<float>(image.cols - 1) - border;
  const float max_y = static_cast<float>(image.rows - 1) - border;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const cv::Point2f& p = points_[i];
    if (p.x < border || p.y < border || p.x > max_x || p.y > max_y) status_[i] = 0;
  }
  stats_.rejected_anchor =
      stats_.tracked - static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
}

void KltFeatureTracker::rejectWithRansac() {
  if (config_.f_threshold <= 0.0 || points_.empty()) return;
  ransac_.reject(previous_xy_, xy_, cv::Size(cameras_.cam0->width(), cameras_.cam0->height()), status_);
  const auto kept = static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
  stats_.rejected_ransac = static_cast<int>(points_.size()) - kept;
  if (stats_.rejected_ransac == 0) return;
  keepTracks(status_);
}

void KltFeatureTracker::applySpreadMask() {
  spread_mask_.build(current_pyramid_.size(), config_.min_dist, points_, track_lengths_, status_);
  const auto kept = static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
  stats_.dropped_by_mask = static_cast<int>(points_.size()) - kept;
  if (stats_.dropped_by_mask == 0) return;
  keepTracks(status_);
}

void KltFeatureTracker::detectNewFeatures(const cv::Mat& image) {
  const std::size_t before = points_.size();
  detector_.detect(image, spread_mask_.freeMask(), config_.max_cnt - static_cast<int>(before), config_.min_dist,
                   points_);
  stats_.detected = static_cast<int>(points_.size() - before);
  for (std::size_t i = before; i < points_.size(); ++i) {
    ids_.push_back(next_id_++);
    track_lengths_.push_back(1);
    const Eigen::Vector2d xy = cameras_.cam0->liftToNormalizedPlane(toEigen(points_[i]));
    xy_.push_back(xy);
    previous_xy_.push_back(xy);  // a new feature has no motion yet
  }
}

void KltFeatureTracker::matchRight(const cv::Mat& right_image) {
  right_pyramid_.build(right_image, config_.klt_window, config_.klt_levels);
  matchRightByKlt(stereo_klt_, current_pyramid_, right_pyramid_, points_, xy_, *cameras_.cam1,
                  epipolar_check_ ? &*epipolar_check_ : nullptr, right_points_, right_xy_, right_status_, stats_);
}

FeatureFrame KltFeatureTracker::makeFrame(TimestampNs t, double dt) const {
  FeatureFrame frame;
  frame.t = t;
  frame.observations.reserve(ids_.size() * 2);
  std::size_t previous_right = 0;  // merge cursor: both id lists are ascending
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    FeatureObservation left;
    left.id = ids_[i];
    left.camera = 0;
    left.uv = toEigen(points_[i]);
    left.xy = xy_[i];
    if (dt > 0.0 && track_lengths_[i] > 1) left.velocity = (xy_[i] - previous_xy_[i]) / dt;
    frame.observations.push_back(left);
    if (!right_status_[i]) continue;
    FeatureObservation right;
    right.id = ids_[i];
    right.camera = 1;
    right.uv = toEigen(right_points_[i]);
    right.xy = right_xy_[i];
    while (previous_right < previous_right_ids_.size() && previous_right_ids_[previous_right] < ids_[i])
      ++previous_right;
    if (dt > 0.0 && previous_right < previous_right_ids_.size() && previous_right_ids_[previous_right] == ids_[i])
      right.velocity = (right_xy_[i] - previous_right_xy_[previous_right]) / dt;
    frame.observations.push_back(right);
  }
  return frame;
}

}  // namespace supervins

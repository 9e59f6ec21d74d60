#include "supervins/frontend/learned_feature_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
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
using frontend_detail::toPoint;

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int ransacMethod(const LearnedTrackerConfig& c) {
  return c.ransac_method == LearnedRansacMethod::kMagsac ? cv::USAC_MAGSAC : cv::RANSAC;
}

// The refinement starts at the matched keypoint, a good guess: one pyramid level above the base
// covers its ~1-2 px error, and the backward check (VINS' 0.5 px) keeps only consistent ones.
features::KltOptions refineKltOptions(const FrontendConfig& c) {
  features::KltOptions o;
  o.window = c.klt_window;
  o.max_level = 1;
  o.backward_check = true;
  o.max_backward_error_px = c.flow_back_max_error_px;
  o.backward_max_level = 1;
  o.backward_from_original = true;
  return o;
}

}  // namespace

nn::LightGlueConfig learnedMatcherConfig(const FrontendConfig& c, const std::filesystem::path& weights) {
  nn::LightGlueConfig g = nn::LightGlueConfig::fromWeights(weights);
  // The score threshold of the matching enhancement is LightGlue's own filter: both keep mutual
  // best matches whose probability reaches it.
  g.filter_threshold = static_cast<float>(c.match_score_threshold);
  // fromWeights switched adaptive depth / width off when the file lacks their heads; keep that.
  if (g.depth_confidence > 0.0f) g.depth_confidence = static_cast<float>(c.learned.depth_confidence);
  if (g.width_confidence > 0.0f) g.width_confidence = static_cast<float>(c.learned.width_confidence);
  return g;
}

void LearnedFeatureTracker::LostTracks::clear() {
  ids.clear();
  lengths.clear();
  keypoints.clear();
  descriptors.clear();
  xy.clear();
  uv.clear();
  age.clear();
  matched.clear();
}

LearnedFeatureTracker::LearnedFeatureTracker(const FrontendConfig& config, TrackerCameras cameras,
                                             const LearnedNetworks& networks)
    : config_(config),
      learned_(config.learned),
      cameras_(std::move(cameras)),
      name_(networks.name),
      extractor_((config.validate(), config.learned.validate(),
                  learnedExtractorOptions(config.learned, networks.extractor, networks.extractor_weights))),
      matcher_(networks.matcher_weights, learnedMatcherConfig(config, networks.matcher_weights)),
      homography_ransac_(features::HomographyRansacOptions{config.ransac_reproj_threshold, config.virtual_focal_px,
                                                           0.995, ransacMethod(config.learned)}),
      fundamental_ransac_(features::FundamentalRansacOptions{config.ransac_reproj_threshold, config.virtual_focal_px,
                                                             0.99, ransacMethod(config.learned)}),
      refine_klt_(refineKltOptions(config)),
      temporal_klt_(temporalKltOptions(config)),
      stereo_klt_(stereoKltOptions(config)) {
  if (!cameras_.cam0) throw std::invalid_argument("LearnedFeatureTracker: cam0 is required");
  extractor_weights_ = networks.extractor_weights.string();
  if (matcher_.config().input_dim != extractor_.descriptorDim())
    throw ConfigError(
        networks.matcher_weights.string(), "matcher_weight_path",
        fmt::format("this matcher takes {}-d descriptors, the extractor {} gives {}-d", matcher_.config().input_dim,
                    networks.extractor_weights.string(), extractor_.descriptorDim()));
  if (cameras_.cam1 && config_.stereo_epipolar_threshold_px > 0.0)
    epipolar_check_.emplace(cameras_.T_cam0_cam1, config_.stereo_epipolar_threshold_px, config_.virtual_focal_px);
  if (config_.equalize) clahe_ = cv::createCLAHE(3.0, cv::Size(8, 8));
  if (config_.klt_anchor_refine) anchors_.emplace(config_);
}

void LearnedFeatureTracker::checkImage(const cv::Mat& image, const camera::CameraModel& camera,
                                       const char* which) const {
  if (image.empty()) throw InputError(fmt::format("front end: the {} image is empty", which));
  if (image.type() != CV_8UC1)
    throw InputError(
        fmt::format("front end: the {} image must be 8-bit grey, found OpenCV type {}", which, image.type()));
  if (image.cols != camera.width() || image.rows != camera.height())
    throw InputError(fmt::format("front end: the {} image is {}x{}, the calibration says {}x{}", which, image.cols,
                                 image.rows, camera.width(), camera.height()));
}

const cv::Mat& LearnedFeatureTracker::prepare(const cv::Mat& image, cv::Mat& buffer) const {
  if (!clahe_) return image;
  clahe_->apply(image, buffer);
  return buffer;
}

FeatureFrame LearnedFeatureTracker::track(const StereoImages& images) {
  checkImage(images.left, *cameras_.cam0, "left");
  const bool has_right = !images.right.empty();
  if (has_right && !cameras_.cam1)
    throw std::invalid_argument("LearnedFeatureTracker: a right image was given to a monocular tracker");
  if (has_right) checkImage(images.right, *cameras_.cam1, "right");
  if (previous_t_ && images.t <= *previous_t_)
    throw InputError(fmt::format("front end: frame time stamp {} is not after the previous one ({})",
                                 formatSeconds(images.t), formatSeconds(*previous_t_)));
  const double dt = previous_t_ ? toSeconds(images.t - *previous_t_) : 0.0;

  stats_ = TrackingStats{};
  learned_stats_ = LearnedTrackingStats{};
  auto t0 = std::chrono::steady_clock::now();
  const cv::Mat& left = prepare(images.left, equalized_left_);
  extractor_.extract(left, current_);
  learned_stats_.extract_ms = msSince(t0);
  learned_stats_.keypoints = static_cast<int>(current_.size());
  frame_features_valid_ = false;
  if (keep_frame_features_) copyFrameFeatures(images.t, left.size());

  // KLT (refinement, the hybrid's tracking and stereo) sees the raw images, what the refinement
  // was measured with; only the networks see the equalised ones when `equalize` is set.
  if (learned_.temporal_matcher == LearnedTemporalMatcher::kKlt) {
    trackWithKlt(images.left);
  } else {
    t0 = std::chrono::steady_clock::now();
    matchToReference();
    learned_stats_.match_ms = msSince(t0);
    t0 = std::chrono::steady_clock::now();
    if (learned_.klt_refine) refineWithKlt(images.left);
    learned_stats_.refine_ms = msSince(t0);
  }
  // Only the hybrid: with LightGlue tracking the same refinement made V101_normal mono worse
  // (ATE 0.0164 -> 0.0258 m, one run each; docs/benchmarks.md "The KLT-first hybrid").
  const bool hybrid = learned_.temporal_matcher == LearnedTemporalMatcher::kKlt;
  if (hybrid) refineRecoveredWithKlt();
  if (anchors_) refineAgainstAnchors(images.left);
  t0 = std::chrono::steady_clock::now();
  rejectWithRansac();
  learned_stats_.ransac_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  applySpreadMask();
  rememberLostTracks();
  detectNewFeatures(images.left.size());
  if (anchors_) anchors_->addMissing(images.left, ids_, uv_);
  learned_stats_.mask_detect_ms = msSince(t0);

  if (has_right && learned_.stereo) {
    if (learned_.stereo_matcher == LearnedStereoMatcher::kKlt)
      matchRightWithKlt(images.left, images.right);
    else
      matchRight(prepare(images.right, equalized_right_));
  } else {
    right_status_.assign(ids_.size(), 0);
  }

  FeatureFrame frame = makeFrame(images.t, dt);
  becomeReference();
  if (hybrid) keepPyramidHistory();
  previous_t_ = images.t;
  return frame;
}

void LearnedFeatureTracker::copyFrameFeatures(TimestampNs t, cv::Size image_size) {
  FrameFeatures& f = frame_features_;
  f.t = t;
  if (f.extractor.empty()) {
    f.extractor = extractor_.descriptorSpace();
    f.weights = extractor_weights_;
  }
  f.descriptor_dim = extractor_.descriptorDim();
  f.image_size = {image_size.width, image_size.height};
  f.network_size = current_.net_size;
  if (static_cast<std::size_t>(frame_feature_keypoints_) > current_.size()) {
    // More keypoints than tracking keeps, from the same forward pass (loop keyframes).
    extractor_.moreKeypoints(current_, static_cast<std::size_t>(frame_feature_keypoints_), more_keypoints_);
    const double sx = static_cast<double>(image_size.width) / current_.net_size.x();
    const double sy = static_cast<double>(image_size.height) / current_.net_size.y();
    f.keypoints.resize(more_keypoints_.size());
    for (std::size_t i = 0; i < more_keypoints_.size(); ++i) {
      const Eigen::Vector2f& k = more_keypoints_.keypoints[i];
      f.keypoints[i] = Eigen::Vector2f(static_cast<float>((k.x() + 0.5) * sx - 0.5),
                                       static_cast<float>((k.y() + 0.5) * sy - 0.5));
    }
    f.scores.assign(more_keypoints_.scores.begin(), more_keypoints_.scores.end());
    f.descriptors.assign(more_keypoints_.descriptors.begin(), more_keypoints_.descriptors.end());
  } else {
    f.keypoints.resize(current_.size());
    for (std::size_t i = 0; i < current_.size(); ++i) f.keypoints[i] = current_.uv[i].cast<float>();
    f.scores.assign(current_.net.scores.begin(), current_.net.scores.end());
    f.descriptors.assign(current_.net.descriptors.begin(), current_.net.descriptors.end());
  }
  const float* dense = extractor_.denseDescriptors();
  f.cells_high = dense != nullptr ? extractor_.cellsHigh() : 0;
  f.cells_wide = dense != nullptr ? extractor_.cellsWide() : 0;
  const auto n = static_cast<std::size_t>(f.cells_high) * static_cast<std::size_t>(f.cells_wide) *
                 static_cast<std::size_t>(f.descriptor_dim);
  if (dense != nullptr)
    f.dense.assign(dense, dense + n);
  else
    f.dense.clear();
  frame_features_valid_ = true;
}

void LearnedFeatureTracker::clearTracks() {
  ids_.clear();
  track_lengths_.clear();
  keypoint_index_.clear();
  uv_.clear();
  xy_.clear();
  previous_xy_.clear();
  recovered_.clear();
  from_uv_.clear();
  previous_matched_.assign(previous_ids_.size(), 0);
  lost_.matched.assign(lost_.ids.size(), 0);
}

void LearnedFeatureTracker::appendTrack(FeatureId id, int length, int keypoint, cv::Point2f uv,
                                        const Eigen::Vector2d& previous_xy, int recovered_from, cv::Point2f from_uv) {
  ids_.push_back(id);
  track_lengths_.push_back(length);
  keypoint_index_.push_back(keypoint);
  uv_.push_back(uv);
  xy_.push_back(cameras_.cam0->liftToNormalizedPlane(toEigen(uv)));
  previous_xy_.push_back(previous_xy);
  recovered_.push_back(static_cast<std::uint8_t>(recovered_from));
  from_uv_.push_back(from_uv);
}

void LearnedFeatureTracker::matchToReference() {
  clearTracks();
  if (reference_keypoints_.empty() || current_.size() == 0) return;

  // The recently lost tracks join the previous frame's keypoints as extra reference points.
  reference_keypoints_.resize(reference_frame_points_);
  reference_descriptors_.resize(reference_frame_points_ * static_cast<std::size_t>(extractor_.descriptorDim()));
  reference_keypoints_.insert(reference_keypoints_.end(), lost_.keypoints.begin(), lost_.keypoints.end());
  reference_descriptors_.insert(reference_descriptors_.end(), lost_.descriptors.begin(), lost_.descriptors.end());

  matcher_.match(reference_keypoints_, reference_descriptors_.data(), reference_size_, current_.net.keypoints,
                 current_.net.descriptors.data(), current_.net_size, match_result_);
  learned_stats_.matches = static_cast<int>(match_result_.matches.size());

  for (const nn::Match& m : match_result_.matches) {
    const auto r = static_cast<std::size_t>(m.index0);
    const auto j = static_cast<std::size_t>(m.index1);
    const cv::Point2f uv = toPoint(current_.uv[j]);
    if (r < reference_frame_points_) {
      const int t = reference_track_[r];
      if (t < 0) continue;  // an untracked keypoint of the previous frame
      const auto ti = static_cast<std::size_t>(t);
      previous_matched_[ti] = 1;
      appendTrack(previous_ids_[ti], previous_lengths_[ti] + 1, static_cast<int>(j), uv, previous_track_xy_[ti], 0,
                  previous_track_uv_[ti]);
    } else {
      const std::size_t l = r - reference_frame_points_;
      lost_.matched[l] = 1;
      appendTrack(lost_.ids[l], lost_.lengths[l] + 1, static_cast<int>(j), uv, lost_.xy[l], lost_.age[l] + 1,
                  lost_.uv[l]);
    }
  }
  stats_.tracked = static_cast<int>(ids_.size());
}

void LearnedFeatureTracker::trackWithKlt(const cv::Mat& left) {
  auto t0 = std::chrono::steady_clock::now();
  clearTracks();
  current_pyramid_.build(left, config_.klt_window, leftPyramidLevels());
  if (!previous_pyramid_.empty() && !previous_track_uv_.empty()) {
    temporal_klt_.track(previous_pyramid_, current_pyramid_, previous_track_uv_, refine_to_, status_);
    for (std::size_t t = 0; t < previous_ids_.size(); ++t) {
      if (!status_[t]) continue;
      previous_matched_[t] = 1;
      appendTrack(previous_ids_[t], previous_lengths_[t] + 1, -1, refine_to_[t], previous_track_xy_[t], 0,
                  previous_track_uv_[t]);
    }
  }
  learned_stats_.klt_tracked = static_cast<int>(ids_.size());
  snapToKeypoints();
  std::swap(previous_pyramid_, current_pyramid_);  // stereo KLT finds this frame's pyramid there
  learned_stats_.refine_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  recoverLostTracks();
  learned_stats_.match_ms = msSince(t0);
  stats_.tracked = static_cast<int>(ids_.size());
}

void LearnedFeatureTracker::snapToKeypoints() {
  // A KLT track keeps KLT's position; the keypoint beside it lends its descriptor, so that the
  // track can be recovered by LightGlue if KLT loses it later, and so that the keypoint does not
  // start a second track on the same point. Nearest first-come: tracks are few (max_cnt), a
  // brute-force search over the keypoints costs ~0.1 ms.
  used_.assign(current_.size(), 0);
  const double max_sq = learned_.klt_max_px * learned_.klt_max_px;
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    const Eigen::Vector2d uv = toEigen(uv_[i]);
    int best = -1;
    double best_sq = max_sq;
    for (std::size_t k = 0; k < current_.size(); ++k) {
      if (used_[k]) continue;
      const double d_sq = (current_.uv[k] - uv).squaredNorm();
      if (d_sq <= best_sq) {
        best_sq = d_sq;
        best = static_cast<int>(k);
      }
    }
    if (best < 0) continue;
    keypoint_index_[i] = best;
    used_[static_cast<std::size_t>(best)] = 1;
    ++learned_stats_.snapped;
  }
}

void LearnedFeatureTracker::recoverLostTracks() {
  if (lost_.ids.empty() || current_.size() == 0) return;
  // Only keypoints no live track claimed can be a lost track's point.
  const auto dim = static_cast<std::size_t>(extractor_.descriptorDim());
  subset_keypoints_.clear();
  subset_descriptors_.clear();
  candidate_keypoint_.clear();
  for (std::size_t k = 0; k < current_.size(); ++k) {
    if (used_[k]) continue;
    subset_keypoints_.push_back(current_.net.keypoints[k]);
    subset_descriptors_.insert(subset_descriptors_.end(), current_.net.descriptors.data() + k * dim,
                               current_.net.descriptors.data() + (k + 1) * dim);
    candidate_keypoint_.push_back(k);
  }
  if (subset_keypoints_.empty()) return;
  matcher_.match(lost_.keypoints, lost_.descriptors.data(), reference_size_, subset_keypoints_,
                 subset_descriptors_.data(), current_.net_size, match_result_);
  learned_stats_.matches = static_cast<int>(match_result_.matches.size());
  for (const nn::Match& m : match_result_.matches) {
    const auto l = static_cast<std::size_t>(m.index0);
    const std::size_t k = candidate_keypoint_[static_cast<std::size_t>(m.index1)];
    lost_.matched[l] = 1;
    used_[k] = 1;
    appendTrack(lost_.ids[l], lost_.lengths[l] + 1, static_cast<int>(k), toPoint(current_.uv[k]), lost_.xy[l],
                lost_.age[l] + 1, lost_.uv[l]);
  }
}

void LearnedFeatureTracker::refineRecoveredWithKlt() {
  // This frame's pyramid is in previous_pyramid_ (the temporal step swapped it there); a track
  // last seen a frames ago was seen in older_pyramids_[a - 2]. One KLT call per age. Lost tracks
  // live at most recovery_frames frames (rememberLostTracks), so a is at most recovery_frames + 1
  // and its pyramid is always kept.
  used_.assign(ids_.size(), 1);
  const double max_sq = learned_.klt_max_px * learned_.klt_max_px;
  for (std::size_t a = 2; a < older_pyramids_.size() + 2; ++a) {
    refine_from_.clear();
    refine_to_.clear();
    refine_index_.clear();
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (static_cast<std::size_t>(recovered_[i]) != a) continue;
      refine_from_.push_back(from_uv_[i]);
      refine_to_.push_back(uv_[i]);
      refine_index_.push_back(i);
    }
    if (refine_index_.empty()) continue;
    const features::ImagePyramid& then = older_pyramids_[a - 2];
    if (then.empty()) {
      status_.assign(refine_index_.size(), 0);
    } else {
      refine_klt_.track(then, previous_pyramid_, refine_from_, refine_to_, status_, true);
    }
    for (std::size_t r = 0; r < refine_index_.size(); ++r) {
      const std::size_t i = refine_index_[r];
      const cv::Point2f d = refine_to_[r] - uv_[i];
      if (!status_[r] || static_cast<double>(d.dot(d)) > max_sq) {
        used_[i] = 0;
        ++learned_stats_.recovered_dropped;
        continue;
      }
      uv_[i] = refine_to_[r];
      xy_[i] = cameras_.cam0->liftToNormalizedPlane(toEigen(uv_[i]));
    }
  }
  if (learned_stats_.recovered_dropped > 0) keepTracks(used_);
  stats_.tracked = static_cast<int>(ids_.size());
}

void LearnedFeatureTracker::keepPyramidHistory() {
  // previous_pyramid_ holds this frame's pyramid (next frame's "previous"), current_pyramid_ the
  // previous frame's: it becomes the 2-frames-ago one, and the oldest buffer is reused.
  older_pyramids_.resize(static_cast<std::size_t>(learned_.recovery_frames));
  if (older_pyramids_.empty()) return;
  std::rotate(older_pyramids_.rbegin(), older_pyramids_.rbegin() + 1, older_pyramids_.rend());
  std::swap(older_pyramids_.front(), current_pyramid_);
}

void LearnedFeatureTracker::keepTracks(const std::vector<std::uint8_t>& keep) {
  keepFlagged(ids_, keep);
  keepFlagged(track_lengths_, keep);
  keepFlagged(keypoint_index_, keep);
  keepFlagged(uv_, keep);
  keepFlagged(xy_, keep);
  keepFlagged(previous_xy_, keep);
  keepFlagged(recovered_, keep);
  keepFlagged(from_uv_, keep);
}

void LearnedFeatureTracker::refineWithKlt(const cv::Mat& left) {
  current_pyramid_.build(left, config_.klt_window, leftPyramidLevels());
  refine_from_.clear();
  refine_to_.clear();
  refine_index_.clear();
  if (!previous_pyramid_.empty()) {
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (recovered_[i]) continue;
      refine_from_.push_back(from_uv_[i]);
      refine_to_.push_back(uv_[i]);
      refine_index_.push_back(i);
    }
  }
  // The hybrid: previous tracks LightGlue did not match are followed by KLT alone.
  const std::size_t matched = refine_from_.size();
  if (learned_.klt_continue && !previous_pyramid_.empty()) {
    for (std::size_t t = 0; t < previous_ids_.size(); ++t) {
      if (previous_matched_[t]) continue;
      refine_from_.push_back(previous_track_uv_[t]);
      refine_to_.push_back(previous_track_uv_[t]);
      refine_index_.push_back(t);
    }
  }
  if (!refine_from_.empty()) {
    refine_klt_.track(previous_pyramid_, current_pyramid_, refine_from_, refine_to_, status_, true);
    used_.assign(ids_.size(), 1);
    const double max_sq = learned_.klt_max_px * learned_.klt_max_px;
    for (std::size_t r = 0; r < matched; ++r) {
      if (!status_[r]) continue;  // KLT lost it: the keypoint stays
      const std::size_t i = refine_index_[r];
      const cv::Point2f d = refine_to_[r] - uv_[i];
      if (static_cast<double>(d.dot(d)) > max_sq) {
        used_[i] = 0;
        ++learned_stats_.klt_dropped;
        continue;
      }
      uv_[i] = refine_to_[r];
      xy_[i] = cameras_.cam0->liftToNormalizedPlane(toEigen(uv_[i]));
      ++learned_stats_.klt_refined;
    }
    if (learned_stats_.klt_dropped > 0) keepTracks(used_);
    for (std::size_t r = matched; r < refine_index_.size(); ++r) {
      if (!status_[r]) continue;
      const std::size_t t = refine_index_[r];
      previous_matched_[t] = 1;  // followed, not lost
      appendTrack(previous_ids_[t], previous_lengths_[t] + 1, -1, refine_to_[r], previous_track_xy_[t], false,
                  previous_track_uv_[t]);
      ++learned_stats_.klt_continued;
    }
    stats_.tracked = static_cast<int>(ids_.size());
  }
  std::swap(previous_pyramid_, current_pyramid_);
}

void LearnedFeatureTracker::refineAgainstAnchors(const cv::Mat& left) {
  status_.assign(ids_.size(), 1);
  stats_.refined_anchor = anchors_->refine(left, ids_, uv_, status_, &anchor_moved_);
  for (std::size_t i = 0; i < ids_.size(); ++i)
    if (anchor_moved_[i]) xy_[i] = cameras_.cam0->liftToNormalizedPlane(toEigen(uv_[i]));
  const auto kept = static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
  stats_.rejected_anchor = static_cast<int>(ids_.size()) - kept;
  if (stats_.rejected_anchor > 0) keepTracks(status_);
}

void LearnedFeatureTracker::rejectWithRansac() {
  if (ids_.empty() || learned_.ransac_model == LearnedRansacModel::kNone) return;
  if (learned_.ransac_model == LearnedRansacModel::kHomography) {
    homography_ransac_.reject(previous_xy_, xy_, status_);
  } else {
    fundamental_ransac_.reject(previous_xy_, xy_, cv::Size(cameras_.cam0->width(), cameras_.cam0->height()), status_);
  }
  const auto kept = static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
  stats_.rejected_ransac = static_cast<int>(ids_.size()) - kept;
  if (stats_.rejected_ransac > 0) keepTracks(status_);
}

void LearnedFeatureTracker::applySpreadMask() {
  spread_mask_.build(cv::Size(cameras_.cam0->width(), cameras_.cam0->height()), config_.min_dist, uv_, track_lengths_,
                     status_);
  const auto kept = static_cast<int>(std::count(status_.begin(), status_.end(), std::uint8_t{1}));
  stats_.dropped_by_mask = static_cast<int>(ids_.size()) - kept;
  if (stats_.dropped_by_mask > 0) keepTracks(status_);
  learned_stats_.recovered =
      static_cast<int>(std::count_if(recovered_.begin(), recovered_.end(), [](std::uint8_t r) { return r != 0; }));
}

void LearnedFeatureTracker::rememberLostTracks() {
  // Tracks of the previous frame that LightGlue did not match, and older lost tracks that are
  // still young enough, stay available for recovery. Tracks removed on purpose (RANSAC
  // outliers, masked) are not lost: their match was found and refused.
  next_lost_.clear();
  if (learned_.recovery_frames <= 0) {
    std::swap(lost_, next_lost_);
    return;
  }
  const auto dim = static_cast<std::size_t>(extractor_.descriptorDim());
  auto remember = [&](FeatureId id, int length, const Eigen::Vector2f& keypoint, const float* descriptor,
                      const Eigen::Vector2d& xy, cv::Point2f uv, int age) {
    next_lost_.ids.push_back(id);
    next_lost_.lengths.push_back(length);
    next_lost_.keypoints.push_back(keypoint);
    next_lost_.descriptors.insert(next_lost_.descriptors.end(), descriptor, descriptor + dim);
    next_lost_.xy.push_back(xy);
    next_lost_.uv.push_back(uv);
    next_lost_.age.push_back(age);
  };
  for (std::size_t t = 0; t < previous_ids_.size(); ++t) {
    if (previous_matched_[t] || previous_keypoint_index_[t] < 0) continue;
    const auto k = static_cast<std::size_t>(previous_keypoint_index_[t]);
    remember(previous_ids_[t], previous_lengths_[t], reference_keypoints_[k], reference_descriptors_.data() + k * dim,
             previous_track_xy_[t], previous_track_uv_[t], 1);
  }
  for (std::size_t l = 0; l < lost_.ids.size(); ++l) {
    if (lost_.matched[l] || lost_.age[l] + 1 > learned_.recovery_frames) continue;
    remember(lost_.ids[l], lost_.lengths[l], lost_.keypoints[l], lost_.descriptors.data() + l * dim, lost_.xy[l],
             lost_.uv[l], lost_.age[l] + 1);
  }
  std::swap(lost_, next_lost_);
}

void LearnedFeatureTracker::detectNewFeatures(cv::Size image_size) {
  const std::size_t before = ids_.size();
  if (static_cast<int>(before) >= config_.max_cnt) return;
  spread_mask_.freeMask().copyTo(free_mask_);  // keeps its allocation from frame to frame
  used_.assign(current_.size(), 0);
  for (const int k : keypoint_index_)
    if (k >= 0) used_[static_cast<std::size_t>(k)] = 1;
  const int radius = static_cast<int>(std::lround(config_.min_dist));
  // Keypoints come in descending score, so the strongest free ones become tracks.
  for (std::size_t k = 0; k < current_.size() && static_cast<int>(ids_.size()) < config_.max_cnt; ++k) {
    if (used_[k]) continue;
    const Eigen::Vector2d& uv = current_.uv[k];
    const int x = static_cast<int>(std::lround(uv.x()));
    const int y = static_cast<int>(std::lround(uv.y()));
    if (x < 0 || y < 0 || x >= image_size.width || y >= image_size.height) continue;
    if (free_mask_.at<std::uint8_t>(y, x) == 0) continue;
    if (radius > 0) cv::circle(free_mask_, cv::Point(x, y), radius, cv::Scalar(0), cv::FILLED);
    // A new track has no motion yet: its previous position is this one.
    appendTrack(next_id_++, 1, static_cast<int>(k), toPoint(uv), cameras_.cam0->liftToNormalizedPlane(uv), 0,
                toPoint(uv));
  }
  stats_.detected = static_cast<int>(ids_.size() - before);
}

int LearnedFeatureTracker::leftPyramidLevels() const {
  const bool stereo_klt = cameras_.cam1 && learned_.stereo && learned_.stereo_matcher == LearnedStereoMatcher::kKlt;
  const bool klt_tracking = learned_.temporal_matcher == LearnedTemporalMatcher::kKlt;
  return stereo_klt || klt_tracking ? std::max(1, config_.klt_levels) : 1;
}

bool LearnedFeatureTracker::temporalStepBuildsPyramid() const {
  return learned_.klt_refine || learned_.temporal_matcher == LearnedTemporalMatcher::kKlt;
}

void LearnedFeatureTracker::matchRightWithKlt(const cv::Mat& left_image, const cv::Mat& right_image) {
  auto t0 = std::chrono::steady_clock::now();
  // The refinement (or the hybrid's tracking) left this frame's pyramid in previous_pyramid_
  // (swapped for the next frame); without either there is none yet.
  if (!temporalStepBuildsPyramid()) {
    previous_pyramid_.build(left_image, config_.klt_window, leftPyramidLevels());
  }
  right_pyramid_.build(right_image, config_.klt_window, config_.klt_levels);
  learned_stats_.stereo_extract_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  matchRightByKlt(stereo_klt_, previous_pyramid_, right_pyramid_, uv_, xy_, *cameras_.cam1,
                  epipolar_check_ ? &*epipolar_check_ : nullptr, right_uv_, right_xy_, right_status_, stats_);
  learned_stats_.stereo_ms = msSince(t0);
}

void LearnedFeatureTracker::matchRight(const cv::Mat& right_image) {
  auto t0 = std::chrono::steady_clock::now();
  extractor_.extract(right_image, right_);
  learned_stats_.stereo_extract_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  matchRightToKeypoints();
  learned_stats_.stereo_ms = msSince(t0);
}

void LearnedFeatureTracker::matchRightToKeypoints() {
  const std::size_t n = ids_.size();
  right_status_.assign(n, 0);
  right_uv_.resize(n);
  right_xy_.resize(n);
  if (n == 0 || right_.size() == 0) return;
  // Only the tracks go to the matcher: the other left keypoints would cost attention and give
  // nothing to the estimator.
  const auto dim = static_cast<std::size_t>(extractor_.descriptorDim());
  // Tracks KLT followed without a keypoint have no descriptor in this frame: they are left out.
  subset_keypoints_.clear();
  subset_descriptors_.clear();
  subset_track_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (keypoint_index_[i] < 0) continue;
    const auto k = static_cast<std::size_t>(keypoint_index_[i]);
    subset_keypoints_.push_back(current_.net.keypoints[k]);
    subset_descriptors_.insert(subset_descriptors_.end(), current_.net.descriptors.data() + k * dim,
                               current_.net.descriptors.data() + (k + 1) * dim);
    subset_track_.push_back(i);
  }
  if (subset_keypoints_.empty()) return;
  matcher_.match(subset_keypoints_, subset_descriptors_.data(), current_.net_size, right_.net.keypoints,
                 right_.net.descriptors.data(), right_.net_size, match_result_);
  for (const nn::Match& m : match_result_.matches) {
    const std::size_t i = subset_track_[static_cast<std::size_t>(m.index0)];
    const Eigen::Vector2d& uv = right_.uv[static_cast<std::size_t>(m.index1)];
    right_uv_[i] = toPoint(uv);
    right_xy_[i] = cameras_.cam1->liftToNormalizedPlane(uv);
    if (epipolar_check_ && !epipolar_check_->accepts(xy_[i], right_xy_[i])) {
      ++stats_.stereo_rejected;
      continue;
    }
    right_status_[i] = 1;
    ++stats_.stereo_matched;
  }
}

FeatureFrame LearnedFeatureTracker::makeFrame(TimestampNs t, double dt) {
  order_.resize(ids_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = i;
  std::sort(order_.begin(), order_.end(), [this](std::size_t a, std::size_t b) { return ids_[a] < ids_[b]; });

  FeatureFrame frame;
  frame.t = t;
  frame.observations.reserve(ids_.size() * 2);
  current_right_.clear();
  std::size_t previous_right = 0;  // merge cursor: both lists ascend by id
  for (const std::size_t i : order_) {
    FeatureObservation left;
    left.id = ids_[i];
    left.camera = 0;
    left.uv = toEigen(uv_[i]);
    left.xy = xy_[i];
    // A recovered track skipped frames: its displacement is not one frame's velocity.
    if (dt > 0.0 && track_lengths_[i] > 1 && !recovered_[i]) left.velocity = (xy_[i] - previous_xy_[i]) / dt;
    frame.observations.push_back(left);
    if (!right_status_[i]) continue;
    FeatureObservation right;
    right.id = ids_[i];
    right.camera = 1;
    right.uv = toEigen(right_uv_[i]);
    right.xy = right_xy_[i];
    while (previous_right < previous_right_.size() && previous_right_[previous_right].first < ids_[i]) ++previous_right;
    if (dt > 0.0 && previous_right < previous_right_.size() && previous_right_[previous_right].first == ids_[i])
      right.velocity = (right_xy_[i] - previous_right_[previous_right].second) / dt;
    frame.observations.push_back(right);
    current_right_.emplace_back(ids_[i], right_xy_[i]);
  }
  std::swap(previous_right_, current_right_);
  return frame;
}

void LearnedFeatureTracker::becomeReference() {
  reference_keypoints_.assign(current_.net.keypoints.begin(), current_.net.keypoints.end());
  reference_descriptors_.assign(current_.net.descriptors.begin(), current_.net.descriptors.end());
  reference_size_ = current_.net_size;
  reference_frame_points_ = current_.size();
  reference_track_.assign(current_.size(), -1);
  for (std::size_t t = 0; t < keypoint_index_.size(); ++t)
    if (keypoint_index_[t] >= 0) reference_track_[static_cast<std::size_t>(keypoint_index_[t])] = static_cast<int>(t);
  previous_ids_ = ids_;
  previous_lengths_ = track_lengths_;
  previous_keypoint_index_ = keypoint_index_;
  previous_track_xy_ = xy_;
  previous_track_uv_ = uv_;
}

std::unique_ptr<FeatureTracker> makeLearnedFeatureTracker(const std::string& name, const FrontendConfig& config,
                                                          const TrackerCameras& cameras) {
  LearnedNetworks networks;
  networks.name = name;
  auto require = [&](const std::string& path, const char* key, const std::string& hint) {
    if (path.empty())
      throw ConfigError("front end config", key, fmt::format("the '{}' front end needs {} ({})", name, key, hint));
    if (!std::filesystem::is_regular_file(path))
      throw ConfigError("front end config", key, fmt::format("'{}' does not exist ({})", path, hint));
    return std::filesystem::path(path);
  };
  if (name == "superpoint" || name == "hybrid") {
    const std::string hint = "the shipped weights are models/*_supervins.safetensors, see config/models.yaml";
    networks.extractor = LearnedExtractorKind::kSuperPoint;
    networks.extractor_weights = require(config.extractor_weight_path, "extractor_weight_path", hint);
    networks.matcher_weights = require(config.matcher_weight_path, "matcher_weight_path", hint);
  } else if (name == "xfeat") {
    const std::string hint =
        "convert ../shared/weights/xfeat_lightglue_onnx/{xfeat_1024_640x360,lighterglue_L3}.onnx with "
        "/usr/bin/python3 training/onnx_to_safetensors.py IN.onnx OUT.safetensors";
    networks.extractor = LearnedExtractorKind::kXFeat;
    networks.extractor_weights = require(config.learned.xfeat_weight_path, "xfeat_weight_path", hint);
    networks.matcher_weights = require(config.learned.lighterglue_weight_path, "lighterglue_weight_path", hint);
  } else {
    throw ConfigError("command line", "frontend", fmt::format("'{}' is not a learned front end", name));
  }
  if (name == "hybrid") {
    FrontendConfig hybrid = config;
    hybrid.learned.temporal_matcher = LearnedTemporalMatcher::kKlt;
    return std::make_unique<LearnedFeatureTracker>(hybrid, cameras, networks);
  }
  return std::make_unique<LearnedFeatureTracker>(config, cameras, networks);
}

}  // namespace supervins

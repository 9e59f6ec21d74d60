#include "supervins/estimator/window_initialiser.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace supervins {

namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

int countUsable(const FeatureManager& features) {
  int n = 0;
  for (const FeatureTrack& tr : features.tracks()) n += features.usable(tr) ? 1 : 0;
  return n;
}

}  // namespace

Quaterniond gravityAlignedOrientation(const ImuBuffer& imu, TimestampNs t_imu) {
  Vector3d mean;
  if (!imu.meanAccel(t_imu, kNsPerSecond, mean) || mean.norm() < 1e-6) return Quaterniond::Identity();
  // The accelerometer measures -gravity in the body frame when at rest: R * mean = (0, 0, g).
  Matrix3d R = Quaterniond::FromTwoVectors(mean.normalized(), Vector3d::UnitZ()).toRotationMatrix();
  R = yawRotation(-yawOf(R)) * R;
  return Quaterniond(R).normalized();
}

bool poseByPnP(WindowState& state, int k, const FeatureManager& features) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  const WindowGeometry g = state.geometry();
  for (const FeatureTrack& tr : features.tracks()) {
    if (!tr.triangulated || tr.anchorFrame() >= k) continue;
    const TrackObservation* o = tr.in(k);
    if (o == nullptr) continue;
    const Vector3d p = features.landmark(tr, g);
    object.emplace_back(p.x(), p.y(), p.z());
    image.emplace_back(o->left.xy.x(), o->left.xy.y());
  }
  if (object.size() < 6) return false;
  RigidPose& T_wb = state.frame(k).T_world_body;
  const RigidPose& T_bc = state.bodyCamera(0);
  const Matrix3d R_wc = T_wb.q.toRotationMatrix() * T_bc.q.toRotationMatrix();
  const Vector3d p_wc = T_wb.p + T_wb.q * T_bc.p;
  const Matrix3d R_cw = R_wc.transpose();
  const Vector3d t_cw = -R_cw * p_wc;
  cv::Mat R_cv, rvec, tvec;
  cv::eigen2cv(R_cw, R_cv);
  cv::Rodrigues(R_cv, rvec);
  cv::eigen2cv(t_cw, tvec);
  if (!cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) {
    return false;
  }
  cv::Rodrigues(rvec, R_cv);
  Matrix3d R_new;
  Vector3d t_new;
  cv::cv2eigen(R_cv, R_new);
  cv::cv2eigen(tvec, t_new);
  if (!R_new.allFinite() || !t_new.allFinite()) return false;
  const Matrix3d R_wc_new = R_new.transpose();
  const Vector3d p_wc_new = -R_new.transpose() * t_new;
  const Matrix3d R_wb = R_wc_new * T_bc.q.toRotationMatrix().transpose();
  T_wb.q = Quaterniond(R_wb).normalized();
  T_wb.p = p_wc_new - R_wb * T_bc.p;
  return true;
}

void anchorTo(WindowState& state, int k, const FrameState& target) {
  const RigidPose& T_k = state.frame(k).T_world_body;
  const Matrix3d R = yawRotation(yawOf(target.T_world_body.q.toRotationMatrix()) - yawOf(T_k.q.toRotationMatrix()));
  const Vector3d offset = target.T_world_body.p - R * T_k.p;
  for (int i = 0; i < state.count(); ++i) {
    FrameState& s = state.frame(i);
    s.T_world_body.p = R * s.T_world_body.p + offset;
    s.T_world_body.q = Quaterniond(R * s.T_world_body.q.toRotationMatrix()).normalized();
    s.velocity = R * s.velocity;
  }
}

bool WindowInitialiser::step(WindowState& state, FeatureManager& features, TimestampNs t, std::string& event) {
  const EstimatorConfig& config = *config_;
  const int k = state.count() - 1;
  std::string message;
  if (config.num_cameras == 2) {
    if (k > 0) poseByPnP(state, k, features);
    features.triangulate(state.geometry());
    if (!state.full()) return false;
    const bool ok = initialiseStereo(state, features, message);
    event = ok ? message : "stereo initialisation: " + message;
    return ok;
  }
  if (!state.full()) return false;
  const bool spans = toSeconds(state.frame(k).t - state.frame(0).t) >= config.init.min_window_span;
  const bool due = spans && (!tried_ || toSeconds(t - last_try_) >= config.init.min_seconds_between_tries);
  if (!due) return false;
  tried_ = true;
  last_try_ = t;
  const bool ok = initialiseMonocular(state, features, message);
  event = ok ? message : "monocular initialisation: " + message;
  return ok;
}

/// Whether the window's mean accelerations (per interval) vary by at least `min_std` [m/s^2];
/// 0 always passes.
bool WindowInitialiser::excitedEnough(const WindowState& state, double min_std, std::string& why) const {
  const int count = state.count();
  if (!(min_std > 0.0) || !config_->use_imu || count < 3) return true;
  Vector3d mean = Vector3d::Zero();
  for (int k = 1; k < count; ++k) mean += state.preintegration(k).delta().v / state.preintegration(k).sumDt();
  mean /= (count - 1);
  double var = 0.0;
  for (int k = 1; k < count; ++k) {
    var += (state.preintegration(k).delta().v / state.preintegration(k).sumDt() - mean).squaredNorm();
  }
  const double sd = std::sqrt(var / (count - 1));
  if (sd >= min_std) return true;
  why = fmt::format("too little excitation (accelerometer std {:.3f} < {:.3f} m/s^2)", sd, min_std);
  return false;
}

/// Gyro bias from the window's frame rotations (after SfM or PnP); re-propagates.
void WindowInitialiser::estimateGyroBias(WindowState& state) const {
  const int count = state.count();
  std::vector<AlignmentFrame> frames(count);
  for (int k = 0; k < count; ++k) {
    frames[k].R_c0_body = state.frame(k).T_world_body.q.toRotationMatrix();
    frames[k].preintegration = &state.preintegration(k);
  }
  const Vector3d bg = solveGyroscopeBias(frames, state.frame(0).gyro_bias);
  for (int k = 0; k < count; ++k) state.frame(k).gyro_bias = bg;
}

/// Stereo(-inertial) initialisation once the window is full: poses came from PnP. Needs every
/// frame of the window to see enough triangulated landmarks: a frame without them (right after
/// a blackout, say) has only an IMU-propagated guess for its pose, which spoils the gyro bias
/// and the PnP velocities below, and the first solves then move the whole window (measured: an
/// 8 cm jump in the output one frame after a re-initialisation whose window held 9 such frames).
bool WindowInitialiser::initialiseStereo(WindowState& state, const FeatureManager& features, std::string& message) {
  const EstimatorConfig& config = *config_;
  const int count = state.count();
  if (!excitedEnough(state, config.init.min_accel_std_stereo, message)) return false;
  for (int k = 0; k < count; ++k) {
    const int seen = features.trackedLandmarksIn(k);
    if (seen < config.init.min_correspondences) {
      message = fmt::format("only {} triangulated landmarks in window frame {} of {} (need {})", seen, k, count,
                            config.init.min_correspondences);
      return false;
    }
  }
  if (config.use_imu) {
    estimateGyroBias(state);
    // Velocities from the PnP positions (central differences), a far better start than the
    // zero velocity VINS-Fusion leaves to the optimiser.
    for (int k = 0; k < count; ++k) {
      const int a = std::max(k - 1, 0), b = std::min(k + 1, count - 1);
      const double dt = toSeconds(state.frame(b).t - state.frame(a).t);
      if (dt > 0.0) state.frame(k).velocity = (state.frame(b).T_world_body.p - state.frame(a).T_world_body.p) / dt;
    }
  }
  message = fmt::format("initialised: stereo{} over {} frames, {} landmarks", config.use_imu ? "-inertial" : "", count,
                        countUsable(features));
  return true;
}

int WindowInitialiser::sfmReference(const FeatureManager& features, int newest, const SfmOptions& options,
                                    Matrix3d& R_rel, Vector3d& t_rel, std::string& why) {
  const EstimatorConfig& config = *config_;
  double best_parallax = 0.0;
  for (int l = 0; l < newest; ++l) {
    features.correspondences(l, newest, corr_);
    if (static_cast<int>(corr_.size()) < config.init.min_correspondences) continue;
    double parallax = 0.0;
    for (const auto& [a, b] : corr_) parallax += (a - b).norm();
    parallax = parallax / static_cast<double>(corr_.size()) * config.focal_length;
    best_parallax = std::max(best_parallax, parallax);
    if (parallax < config.init.min_parallax_px) continue;
    if (relativePoseFivePoint(corr_, options, R_rel, t_rel)) return l;
  }
  why = fmt::format("not enough parallax for monocular SfM yet (best {:.1f} px, need {:.1f})", best_parallax,
                    config.init.min_parallax_px);
  return -1;
}

void WindowInitialiser::applyAlignment(WindowState& state, const std::vector<AlignmentFrame>& frames,
                                       const AlignmentResult& aligned, const Vector3d& gyro_bias) const {
  const Vector3d& t_bc = state.bodyCamera(0).p;
  Matrix3d R0 = rotationGravityToWorld(aligned.gravity_c0);
  R0 = yawRotation(-yawOf(R0 * frames[0].R_c0_body)) * R0;
  const double s = aligned.scale;
  const Vector3d origin = s * frames[0].p_c0_cam - frames[0].R_c0_body * t_bc;
  for (int k = 0; k < state.count(); ++k) {
    const Matrix3d& R = frames[k].R_c0_body;
    FrameState& f = state.frame(k);
    f.T_world_body.p = R0 * (s * frames[k].p_c0_cam - R * t_bc - origin);
    f.T_world_body.q = Quaterniond(R0 * R).normalized();
    f.velocity = R0 * (R * aligned.velocity_body[k]);
    f.gyro_bias = gyro_bias;
    f.accel_bias.setZero();
  }
}

/// Monocular-inertial initialisation: SfM on the window, then gyro bias, velocities, gravity
/// and scale. On success the window states are metric and gravity aligned.
bool WindowInitialiser::initialiseMonocular(WindowState& state, FeatureManager& features, std::string& message) {
  const EstimatorConfig& config = *config_;
  const int count = state.count();
  if (!excitedEnough(state, config.init.min_accel_std, message)) return false;
  SfmOptions sfm_options;
  sfm_options.ransac_threshold = config.init.relative_pose_threshold_px / config.focal_length;
  sfm_options.min_inliers = config.init.min_relative_pose_inliers;
  sfm_options.max_ba_seconds = config.init.sfm_ba_seconds;
  Matrix3d R_rel;
  Vector3d t_rel;
  const int reference = sfmReference(features, count - 1, sfm_options, R_rel, t_rel, message);
  if (reference < 0) return false;
  sfm_tracks_.clear();
  for (const FeatureTrack& tr : features.tracks()) {
    if (tr.observations.size() < 2) continue;
    SfmTrack s;
    for (const TrackObservation& o : tr.observations) s.observations.emplace_back(o.frame, o.left.xy);
    sfm_tracks_.push_back(std::move(s));
  }
  const SfmResult sfm = reconstructWindow(count, reference, R_rel, t_rel, sfm_tracks_, sfm_options);
  if (!sfm.ok) {
    message = sfm.failure;
    return false;
  }
  const Matrix3d R_bc = state.bodyCamera(0).q.toRotationMatrix();
  std::vector<AlignmentFrame> frames(count);
  for (int k = 0; k < count; ++k) {
    frames[k].R_c0_body = sfm.R_ref_cam[k] * R_bc.transpose();
    frames[k].p_c0_cam = sfm.p_ref_cam[k];
    frames[k].preintegration = &state.preintegration(k);
  }
  // Save the pre-integrations' biases: a failed alignment must leave them as they were.
  const Vector3d bg_before = state.frame(0).gyro_bias;
  const Vector3d bg = solveGyroscopeBias(frames, bg_before);
  AlignmentOptions align_options{config.g_norm, config.init.max_gravity_norm_error, config.init.max_scale};
  const AlignmentResult aligned = alignVisualInertial(frames, state.bodyCamera(0).p, align_options);
  if (!aligned.ok) {
    for (int k = 1; k < count; ++k) {
      state.preintegration(k).repropagate(state.preintegration(k).linearizedAccelBias(), bg_before);
    }
    message = aligned.failure;
    return false;
  }
  applyAlignment(state, frames, aligned, bg);
  for (FeatureTrack& tr : features.tracks()) {
    tr.triangulated = false;
    tr.depth = -1.0;
  }
  features.triangulate(state.geometry());
  message = fmt::format(
      "initialised: monocular SfM (reference frame {} of {}, {} points) + visual-inertial alignment, scale {:.3f}",
      reference, count, countUsable(features), aligned.scale);
  return true;
}

}  // namespace supervins

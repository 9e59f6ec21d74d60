#include "supervins/estimator/feature_manager.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace supervins {

const TrackObservation* FeatureTrack::in(int frame) const {
  for (const TrackObservation& o : observations) {
    if (o.frame == frame) return &o;
    if (o.frame > frame) break;
  }
  return nullptr;
}

FeatureManager::FeatureManager(const EstimatorConfig& config) : config_(&config) {}

void FeatureManager::clear() {
  tracks_.clear();
  index_.clear();
  last_track_count_ = last_new_count_ = 0;
}

bool FeatureManager::addFrame(int slot, const FeatureFrame& frame, double td) {
  addObservations(slot, frame, td);
  return keepPrevious(slot);
}

void FeatureManager::addObservations(int slot, const FeatureFrame& frame, double td) {
  int tracked = 0, fresh = 0;
  const auto& obs = frame.observations;
  for (std::size_t i = 0; i < obs.size();) {
    // Group the (id, camera) rows of one feature.
    std::size_t j = i;
    const FeatureObservation* left = nullptr;
    const FeatureObservation* right = nullptr;
    for (; j < obs.size() && obs[j].id == obs[i].id; ++j) {
      if (obs[j].camera == 0 && left == nullptr) left = &obs[j];
      if (obs[j].camera == 1 && right == nullptr) right = &obs[j];
    }
    i = j;
    if (left == nullptr) continue;  // a right-only feature carries no anchor ray
    TrackObservation o;
    o.frame = slot;
    o.left = FeatureMeasurement{left->xy, left->velocity, td};
    o.left_uv = left->uv;
    if (right != nullptr && config_->num_cameras == 2) {
      o.has_right = true;
      o.right = FeatureMeasurement{right->xy, right->velocity, td};
    }
    auto it = index_.find(left->id);
    if (it == index_.end()) {
      index_.emplace(left->id, tracks_.size());
      FeatureTrack t;
      t.id = left->id;
      t.reported_velocity = {o.left.velocity, o.right.velocity};
      t.first_velocity_missing = o.left.velocity.isZero();
      t.observations.push_back(o);
      tracks_.push_back(std::move(t));
      ++fresh;
    } else {
      if (extendTrack(tracks_[it->second], o, slot)) ++tracked;
    }
  }
  last_track_count_ = tracked;
  last_new_count_ = fresh;
}

bool FeatureManager::extendTrack(FeatureTrack& t, TrackObservation o, int slot) {
  if (t.lastFrame() >= slot) return false;  // duplicate id in one frame: keep the first
  // The velocity that moves a measurement along its track for the time offset (td) must not
  // share that measurement's noise. A front end reports v_k = (xy_k - xy_k-1) / dt, and with
  // it the offset that best explains the noise is +dt (the corrected measurement is then
  // xy_k-1): on simulated data with 0.5 px noise and no offset the estimate drifted to
  // +14 ms (stereo) and +17 ms (mono) in 8 s (tests/estimator/test_estimator_options.cpp).
  // So the newest measurement moves with the previous frame's velocity and, once the next
  // frame is in, with the central difference (v_k + v_k+1) / 2 =
  // (xy_k+1 - xy_k-1) / (2 dt), both independent of its own noise. A new track's first
  // measurement takes v_3 (its second-frame velocity v_2 shares its noise). Only with
  // estimate_td: with td fixed the velocities multiply (td - td_i) = 0, and runs stay
  // byte-identical to before (the marginalisation still linearises the constant td block).
  const std::array<Eigen::Vector2d, 2> reported = {o.left.velocity, o.right.velocity};
  if (config_->estimate_td && t.lastFrame() == slot - 1) {
    TrackObservation& previous = t.observations.back();
    const bool previous_is_new = t.observations.size() == 1 && t.first_velocity_missing;
    for (int c = 0; c < 2; ++c) {
      FeatureMeasurement& m = c == 0 ? previous.left : previous.right;
      m.velocity = previous_is_new ? reported[c] : 0.5 * (t.reported_velocity[c] + reported[c]);
    }
    if (t.observations.size() == 2 && t.first_velocity_missing && t.observations[0].frame == slot - 2) {
      t.observations[0].left.velocity = reported[0];
      t.observations[0].right.velocity = reported[1];
    }
    o.left.velocity = t.reported_velocity[0];
    o.right.velocity = t.reported_velocity[1];
  }
  t.reported_velocity = reported;
  t.observations.push_back(o);
  return true;
}

bool FeatureManager::keepPrevious(int slot) const {
  const int tracked = last_track_count_, fresh = last_new_count_;
  int long_tracks = 0;
  for (const FeatureTrack& t : tracks_) {
    if (t.lastFrame() == slot && t.observations.size() >= 4) ++long_tracks;
  }
  // VINS-Fusion's rule: too few tracks, few long tracks or a flood of new features means the
  // view changed a lot, so keep the previous frame.
  if (slot < 2 || tracked < config_->keyframe_min_tracked || long_tracks < config_->keyframe_min_long_tracks ||
      fresh > config_->keyframe_max_new_ratio * tracked) {
    return true;
  }

  double parallax_sum = 0.0;
  int parallax_count = 0;
  for (const FeatureTrack& t : tracks_) {
    const TrackObservation* a = t.in(slot - 2);
    const TrackObservation* b = t.in(slot - 1);
    if (a == nullptr || b == nullptr) continue;
    parallax_sum += (a->left.xy - b->left.xy).norm();
    ++parallax_count;
  }
  if (parallax_count == 0) return true;
  return parallax_sum / parallax_count * config_->focal_length >= config_->keyframe_parallax;
}

bool FeatureManager::usable(const FeatureTrack& t) const {
  if (!t.triangulated) return false;
  const int n = static_cast<int>(t.observations.size());
  if (n >= config_->min_track_length) return true;
  // A stereo track constrains the poses from its second frame on.
  return n >= 2 && t.observations.front().has_right;
}

bool FeatureManager::triangulateTrack(FeatureTrack& t, const WindowGeometry& g) {
  const int anchor = t.anchorFrame();
  const Eigen::Matrix3d R_wa = g.cameraRotation(anchor, 0);
  const Eigen::Vector3d p_wa = g.cameraPosition(anchor, 0);
  // DLT in the anchor camera's frame: for each view with R_ca, t_ca (anchor -> view), the rows
  // x * P3 - P1 and y * P3 - P2 of P = [R_ca | t_ca].
  Eigen::Matrix<double, Eigen::Dynamic, 4> A(4 * t.observations.size(), 4);
  int rows = 0;
  auto addView = [&](int frame, int cam, const Eigen::Vector2d& xy) {
    const Eigen::Matrix3d R_wc = g.cameraRotation(frame, cam);
    const Eigen::Vector3d p_wc = g.cameraPosition(frame, cam);
    const Eigen::Matrix3d R_ca = R_wc.transpose() * R_wa;
    const Eigen::Vector3d t_ca = R_wc.transpose() * (p_wa - p_wc);
    Eigen::Matrix<double, 3, 4> P;
    P << R_ca, t_ca;
    A.row(rows++) = xy.x() * P.row(2) - P.row(0);
    A.row(rows++) = xy.y() * P.row(2) - P.row(1);
  };
  for (const TrackObservation& o : t.observations) {
    addView(o.frame, 0, o.left.xy);
    if (o.has_right) addView(o.frame, 1, o.right.xy);
  }
  if (rows < 4) return false;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X.w()) < 1e-12) return false;  // at infinity
  const Eigen::Vector3d p_a = X.head<3>() / X.w();
  double depth = p_a.z();
  if (!std::isfinite(depth) || depth > config_->max_depth) return false;
  if (depth < config_->min_depth) {
    // VINS: a point triangulated too close (or behind) is left to the optimiser at a neutral depth.
    depth = config_->init_depth;
  }
  t.depth = depth;
  t.triangulated = true;
  // The landmark must be in front of every camera that saw it and explain the observations.
  const Eigen::Vector3d p_w = landmark(t, g);
  for (const TrackObservation& o : t.observations) {
    for (int cam = 0; cam < (o.has_right ? 2 : 1); ++cam) {
      const Eigen::Vector3d p_c = g.cameraRotation(o.frame, cam).transpose() * (p_w - g.cameraPosition(o.frame, cam));
      if (p_c.z() <= 0.0) {
        t.triangulated = false;
        return false;
      }
    }
  }
  if (meanReprojectionError(t, g) * config_->focal_length > config_->outlier_reprojection_px &&
      depth != config_->init_depth) {
    t.triangulated = false;
    return false;
  }
  return true;
}

void FeatureManager::triangulate(const WindowGeometry& geometry) {
  for (FeatureTrack& t : tracks_) {
    if (t.triangulated) continue;
    const bool stereo = t.observations.front().has_right;
    if (t.observations.size() < 2 && !stereo) continue;
    triangulateTrack(t, geometry);
  }
}

Eigen::Vector3d FeatureManager::landmark(const FeatureTrack& t, const WindowGeometry& g) const {
  const TrackObservation& a = t.observations.front();
  const Eigen::Vector3d p_c(a.left.xy.x() * t.depth, a.left.xy.y() * t.depth, t.depth);
  return g.cameraRotation(a.frame, 0) * p_c + g.cameraPosition(a.frame, 0);
}

double FeatureManager::meanReprojectionError(const FeatureTrack& t, const WindowGeometry& g) const {
  const Eigen::Vector3d p_w = landmark(t, g);
  double sum = 0.0;
  int n = 0;
  for (const TrackObservation& o : t.observations) {
    for (int cam = 0; cam < (o.has_right ? 2 : 1); ++cam) {
      if (cam == 0 && &o == &t.observations.front()) continue;  // the anchor reprojects exactly
      const Eigen::Vector3d p_c = g.cameraRotation(o.frame, cam).transpose() * (p_w - g.cameraPosition(o.frame, cam));
      const Eigen::Vector2d& xy = cam == 0 ? o.left.xy : o.right.xy;
      sum += (p_c.head<2>() / p_c.z() - xy).norm();
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

int FeatureManager::removeOutliers(const WindowGeometry& geometry) {
  int removed = 0;
  for (FeatureTrack& t : tracks_) {
    if (!t.triangulated) continue;
    const bool bad = t.depth <= 0.0 ||
                     (usable(t) && meanReprojectionError(t, geometry) * config_->focal_length >
                                       config_->outlier_reprojection_px);
    if (bad) {
      t.observations.clear();
      ++removed;
    }
  }
  if (removed > 0) eraseEmptyTracks();
  return removed;
}

void FeatureManager::moveAnchor(FeatureTrack& t, const WindowGeometry& g, int old_frame, int new_frame) const {
  if (!t.triangulated) return;
  const TrackObservation& a = t.observations.front();  // still the old anchor here
  const Eigen::Vector3d p_c(a.left.xy.x() * t.depth, a.left.xy.y() * t.depth, t.depth);
  const Eigen::Vector3d p_w = g.cameraRotation(old_frame, 0) * p_c + g.cameraPosition(old_frame, 0);
  const Eigen::Vector3d p_new = g.cameraRotation(new_frame, 0).transpose() * (p_w - g.cameraPosition(new_frame, 0));
  if (p_new.z() > 0.0) {
    t.depth = p_new.z();
  } else {
    t.triangulated = false;  // re-triangulated later from what is left
    t.depth = -1.0;
  }
}

void FeatureManager::removeOldest(const WindowGeometry* geometry) {
  for (FeatureTrack& t : tracks_) {
    if (t.anchorFrame() == 0) {
      if (t.observations.size() >= 2 && geometry != nullptr) {
        moveAnchor(t, *geometry, 0, t.observations[1].frame);
      } else {
        t.triangulated = false;
        t.depth = -1.0;
      }
      t.observations.erase(t.observations.begin());
    }
    for (TrackObservation& o : t.observations) --o.frame;
  }
  eraseEmptyTracks();
}

void FeatureManager::removeSecondNewest(int newest, const WindowGeometry& geometry) {
  const int leaving = newest - 1;
  for (FeatureTrack& t : tracks_) {
    auto& obs = t.observations;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (obs[k].frame != leaving) continue;
      if (k == 0) {
        if (obs.size() >= 2) {
          moveAnchor(t, geometry, leaving, obs[1].frame);
        } else {
          t.triangulated = false;
        }
      }
      obs.erase(obs.begin() + static_cast<std::ptrdiff_t>(k));
      break;
    }
    for (TrackObservation& o : obs) {
      if (o.frame == newest) o.frame = leaving;
    }
  }
  eraseEmptyTracks();
}

void FeatureManager::eraseEmptyTracks() {
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(), [](const FeatureTrack& t) { return t.observations.empty(); }),
                tracks_.end());
  rebuildIndex();
}

void FeatureManager::rebuildIndex() {
  index_.clear();
  for (std::size_t i = 0; i < tracks_.size(); ++i) index_.emplace(tracks_[i].id, i);
}

int FeatureManager::trackedLandmarksIn(int frame) const {
  int n = 0;
  for (const FeatureTrack& t : tracks_) {
    if (usable(t) && t.in(frame) != nullptr) ++n;
  }
  return n;
}

void FeatureManager::correspondences(int a, int b, std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& out) const {
  out.clear();
  for (const FeatureTrack& t : tracks_) {
    const TrackObservation* oa = t.in(a);
    const TrackObservation* ob = t.in(b);
    if (oa != nullptr && ob != nullptr) out.emplace_back(oa->left.xy, ob->left.xy);
  }
}

}  // namespace supervins

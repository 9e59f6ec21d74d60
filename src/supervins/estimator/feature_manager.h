#pragma once
// The feature tracks of the sliding window: which window frame saw which feature where (left
// and, in stereo, right camera), the keyframe decision by parallax, multi-view triangulation
// into an inverse depth anchored in the track's first frame, and the bookkeeping when a frame
// leaves the window (anchor hand-over) or a track turns out to be an outlier.
//
// Window frames are addressed by slot: 0 is the oldest, the newest is the highest slot in use.

#include <array>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "supervins/estimator/estimator_config.h"
#include "supervins/estimator/reprojection_factors.h"
#include "supervins/types/feature_frame.h"

namespace supervins {

struct TrackObservation {
  int frame = 0;  ///< window slot
  FeatureMeasurement left;
  Eigen::Vector2d left_uv = Eigen::Vector2d::Zero();
  bool has_right = false;
  FeatureMeasurement right;
};

struct FeatureTrack {
  FeatureId id = 0;
  /// In increasing frame order; a front end may skip frames, so slots need not be consecutive.
  std::vector<TrackObservation> observations;
  /// Depth along the anchor (first) observation's cam0 ray [m]; valid when `triangulated`.
  double depth = -1.0;
  bool triangulated = false;
  /// The front end's image velocities (cam0, cam1) at the track's last observation; see addFrame.
  std::array<Eigen::Vector2d, 2> reported_velocity = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  /// The front end reported no velocity for the first observation (a new track): it gets one
  /// from the later observations.
  bool first_velocity_missing = false;

  int anchorFrame() const { return observations.front().frame; }
  int lastFrame() const { return observations.back().frame; }
  const TrackObservation* in(int frame) const;
};

/// Where the window's frames and cameras are: body poses per slot and the extrinsics.
struct WindowGeometry {
  const Eigen::Vector3d* P = nullptr;     ///< body positions, indexed by slot
  const Eigen::Quaterniond* Q = nullptr;  ///< body orientations, indexed by slot
  std::array<Eigen::Vector3d, 2> t_bc{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Matrix3d, 2> R_bc{Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};

  Eigen::Vector3d cameraPosition(int frame, int cam) const { return P[frame] + Q[frame] * t_bc[cam]; }
  Eigen::Matrix3d cameraRotation(int frame, int cam) const { return Q[frame].toRotationMatrix() * R_bc[cam]; }
};

class FeatureManager {
 public:
  explicit FeatureManager(const EstimatorConfig& config);

  void clear();

  /// Adds the features of the frame in `slot` (the newest) measured with time offset `td`.
  /// Returns whether the frame before it should stay as a keyframe: VINS' rule (few tracks,
  /// many new features, or average parallax between the two frames before the newest of at
  /// least keyframe_parallax / focal_length).
  bool addFrame(int slot, const FeatureFrame& frame, double td);

  /// Triangulates the tracks that have no depth yet from all their observations (cam0 and
  /// cam1). Depths below min_depth become init_depth (VINS); tracks behind a camera, beyond
  /// max_depth or with a mean reprojection error above the outlier threshold stay without.
  void triangulate(const WindowGeometry& geometry);

  /// Whether a track takes part in the window optimisation.
  bool usable(const FeatureTrack& track) const;

  /// The oldest frame leaves. With `geometry` (the poses before the slide), a track anchored
  /// in it keeps its landmark, re-expressed in its next observation's frame; without (during
  /// initialisation) it loses its depth. Slots shift down by one.
  void removeOldest(const WindowGeometry* geometry);
  /// The frame in slot `newest - 1` leaves; the newest moves into its slot. A track anchored in
  /// the leaving frame hands its landmark to its next observation (using `geometry`).
  void removeSecondNewest(int newest, const WindowGeometry& geometry);

  /// Mean reprojection error of a track over all its observations [normalised-plane units].
  double meanReprojectionError(const FeatureTrack& track, const WindowGeometry& geometry) const;
  /// Removes triangulated tracks whose mean reprojection error exceeds the outlier threshold
  /// or whose depth turned non-positive; returns how many.
  int removeOutliers(const WindowGeometry& geometry);

  /// The landmark of a triangulated track in the world frame.
  Eigen::Vector3d landmark(const FeatureTrack& track, const WindowGeometry& geometry) const;

  std::vector<FeatureTrack>& tracks() { return tracks_; }
  const std::vector<FeatureTrack>& tracks() const { return tracks_; }
  /// Number of triangulated, usable tracks observed in `frame`.
  int trackedLandmarksIn(int frame) const;
  /// Features that `a` and `b` both observed in cam0: (xy in a, xy in b).
  void correspondences(int a, int b, std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& out) const;

  /// Statistics of the last addFrame().
  int lastTrackCount() const { return last_track_count_; }
  int lastNewCount() const { return last_new_count_; }

 private:
  /// The frame's features as observations in `slot`: new tracks or extensions of existing ones.
  void addObservations(int slot, const FeatureFrame& frame, double td);
  /// Appends `o` (in `slot`) to a track; false for a second observation in the same frame.
  bool extendTrack(FeatureTrack& track, TrackObservation o, int slot);
  /// The keyframe rule on the tracks after addObservations(slot).
  bool keepPrevious(int slot) const;
  void eraseEmptyTracks();
  void rebuildIndex();
  bool triangulateTrack(FeatureTrack& track, const WindowGeometry& geometry);
  void moveAnchor(FeatureTrack& track, const WindowGeometry& geometry, int old_frame, int new_frame) const;

  const EstimatorConfig* config_;
  std::vector<FeatureTrack> tracks_;
  std::unordered_map<FeatureId, std::size_t> index_;
  int last_track_count_ = 0;
  int last_new_count_ = 0;
};

}  // namespace supervins

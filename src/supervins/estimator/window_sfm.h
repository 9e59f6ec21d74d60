#pragma once
// Up-to-scale structure from motion over the window's frames, for monocular initialisation
// (VINS-Mono's GlobalSFM, re-cut): the relative pose of a reference frame l and the newest
// frame by the 5-point algorithm, triangulation, PnP for the frames in between and before,
// then a bundle adjustment of all camera poses and points. Everything is in the normalised
// image plane of cam0, and the result is expressed in the camera frame of l.

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace supervins {

struct SfmTrack {
  /// (frame, normalised-plane point) in increasing frame order.
  std::vector<std::pair<int, Eigen::Vector2d>> observations;
  bool triangulated = false;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

struct SfmOptions {
  /// RANSAC threshold of the 5-point solver on the normalised plane.
  double ransac_threshold = 0.3 / 460.0;
  int min_inliers = 12;
  /// PnP needs at least this many triangulated points in a frame.
  int min_pnp_points = 10;
  /// Bundle-adjustment iteration cap (VINS: 200 with a 0.2 s budget).
  int max_ba_iterations = 50;
  double max_ba_seconds = 0.2;
};

/// Relative pose of frame b with respect to frame a from normalised-plane correspondences:
/// x_b = R x_a + t with |t| = 1. Returns false when too few inliers support it.
bool relativePoseFivePoint(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& correspondences,
                           const SfmOptions& options, Eigen::Matrix3d& R, Eigen::Vector3d& t, int* inliers = nullptr);

struct SfmResult {
  bool ok = false;
  std::string failure;
  /// Camera-to-reference transforms per frame: p_ref = R_ref_cam[k] * p_cam + p_ref_cam[k].
  std::vector<Eigen::Matrix3d> R_ref_cam;
  std::vector<Eigen::Vector3d> p_ref_cam;
};

/// Reconstructs `num_frames` frames given the relative pose (R, t) of the newest frame with
/// respect to frame `reference` (x_newest = R x_ref + t). `tracks` gain their 3D points.
SfmResult reconstructWindow(int num_frames, int reference, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                            std::vector<SfmTrack>& tracks, const SfmOptions& options);

}  // namespace supervins

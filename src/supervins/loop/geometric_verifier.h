#pragma once
// Geometric verification of a loop candidate: PnP RANSAC of the query's features (normalised
// image points) against the candidate's 3D points (its body frame), through the putative
// matches. Accepted when enough matches are inliers and the resulting relative pose is
// plausible: gravity (roll/pitch) agrees with the VIO, and yaw and distance stay within what a
// revisit can be (VINS-Fusion's gates). The result is the relative pose T_candidate_query of
// the two bodies, which becomes a loop edge of the pose graph.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "supervins/loop/keyframe_matcher.h"
#include "supervins/loop/loop_keyframe.h"

namespace supervins::loop {

struct GeometricVerifierConfig {
  /// Focal length of the camera in pixels (the pipeline sets it from the calibration); turns
  /// the pixel threshold into one on the normalised plane.
  double focal_length_px = 460.0;
  /// PnP RANSAC inlier threshold, pixels.
  double reprojection_threshold_px = 3.0;
  /// Minimum inliers to accept (VINS-Fusion's MIN_LOOP_NUM is 25). The candidate's points are
  /// only the estimator's triangulated features (~100-150 with KLT), and true revisits verify
  /// with 9-30 of them; with max_translation_sigma_m, 12 accepted no false loop on the loop
  /// recall benchmark (docs/benchmarks.md, "Loop recall (issue 20)").
  int min_inliers = 12;
  int ransac_iterations = 200;
  double ransac_confidence = 0.999;
  /// Largest angle between gravity in the query body as the VIO sees it and as PnP implies.
  double max_gravity_error_deg = 10.0;
  /// Largest relative yaw / distance between the two bodies (VINS-Fusion: 30 deg, 20 m).
  double max_relative_yaw_deg = 30.0;
  double max_relative_distance_m = 20.0;
  /// The loop's covariance (VerifiedLoop::covariance) assumes an image noise of the inliers'
  /// RMS reprojection error, but at least this many pixels (a few inliers can fit by chance).
  double min_pixel_sigma_px = 1.0;
  /// ... and that each 3D point of the candidate is uncertain along its ray by this fraction of
  /// its distance from the candidate's camera (triangulated points are uncertain in depth; the
  /// reprojection residuals cannot show an error PnP absorbs into its pose).
  double point_depth_sigma_fraction = 0.0;
  /// A loop whose PnP pose is this uncertain (sqrt of the translation covariance's trace) is
  /// refused: it would say little to the pose graph, and such poses come from a few inliers
  /// clustered in a corner or far away, the ones that land the right place with a wrong pose
  /// (V1_01 stereo: 0.45 m / 7 deg off with sigma 0.10 m). 0: no limit.
  double max_translation_sigma_m = 0.05;
};

struct VerifiedLoop {
  /// Pose of the query body in the candidate body frame.
  Eigen::Isometry3d T_candidate_query = Eigen::Isometry3d::Identity();
  int matches = 0;  ///< putative matches whose candidate feature has a 3D point
  int inliers = 0;
  std::vector<KeyframeMatch> inlier_matches;
  /// Covariance of the loop edge's measurement [x, y, z of T_candidate_query.translation(),
  /// relative yaw (rad)] from the refined PnP: (sum J^T W J)^-1 over the inliers, W^-1 = sigma^2
  /// (the inliers' RMS reprojection error, at least min_pixel_sigma_px) plus the point's depth
  /// uncertainty as seen in the query (point_depth_sigma_fraction), propagated to the edge.
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Identity();
  double rms_reprojection_px = 0.0;
  /// Inliers of the reverse direction when fused with it (fuseDirections), else 0.
  int reverse_inliers = 0;
};

struct VerificationOutcome {
  std::optional<VerifiedLoop> loop;
  /// Why it was rejected ("12 inliers < 25"), empty when accepted.
  std::string rejection;
  int matches = 0;
  int inliers = 0;
};

/// Both directions of one loop: `forward` verified the candidate's 3D points in the query
/// image, `reverse` the query's points in the candidate image (verify() with the roles
/// swapped: its T_candidate_query is the candidate's pose in the query frame). Their edge
/// measurements are fused by their information (the two keyframes' points err
/// independently). Returns nothing when they disagree beyond their covariances (chi-square of
/// the difference > `max_chi2`, 4 dof).
std::optional<VerifiedLoop> fuseDirections(const VerifiedLoop& forward, const VerifiedLoop& reverse,
                                           const Eigen::Matrix3d& R_world_query_vio,
                                           const Eigen::Matrix3d& R_world_candidate_vio, double max_chi2,
                                           double* chi2 = nullptr);

class GeometricVerifier {
 public:
  explicit GeometricVerifier(GeometricVerifierConfig config = {}) : config_(config) {}

  /// `R_world_query_vio` and `R_world_candidate_vio` are the VIO orientations of the two
  /// bodies (for the gravity and yaw gates; their yaw drift cancels in the relative yaw).
  VerificationOutcome verify(const LoopKeyframe& query, const LoopKeyframe& candidate,
                             const std::vector<KeyframeMatch>& matches, const Eigen::Matrix3d& R_world_query_vio,
                             const Eigen::Matrix3d& R_world_candidate_vio) const;

  const GeometricVerifierConfig& config() const { return config_; }

 private:
  GeometricVerifierConfig config_;
};

}  // namespace supervins::loop

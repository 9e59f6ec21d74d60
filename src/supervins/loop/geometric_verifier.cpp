#include "supervins/loop/geometric_verifier.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "supervins/loop/four_dof.h"

namespace supervins::loop {

namespace {

// PnP's (rvec, tvec): the candidate body's pose in the query camera.
Eigen::Isometry3d queryCameraFromCandidate(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Eigen::Isometry3d candidateQueryFromPnp(const cv::Mat& rvec, const cv::Mat& tvec, const Eigen::Isometry3d& T_body_cam) {
  return queryCameraFromCandidate(rvec, tvec).inverse() * T_body_cam.inverse();
}

// What a loop edge measures (pose_graph.h): the query's position in the candidate body and the
// relative yaw, with the candidate's roll and pitch from the VIO (its yaw cancels).
Eigen::Vector4d edgeMeasurement(const Eigen::Isometry3d& T_candidate_query, const Eigen::Matrix3d& R_world_candidate) {
  const double yaw = normalizeAngle(yawPitchRoll(R_world_candidate * T_candidate_query.linear()).yaw -
                                    yawPitchRoll(R_world_candidate).yaw);
  Eigen::Vector4d m;
  m << T_candidate_query.translation(), yaw;
  return m;
}

// The PnP pose's covariance (rvec, tvec) on the inliers, (sum J_i^T W_i J_i)^-1, propagated to
// the edge's measurement by central differences. W_i^-1 = sigma^2 I + the image covariance of the
// point's own error, `depth_fraction` of its distance from the candidate camera along its ray
// (triangulation is uncertain in depth). sigma on the normalised plane.
Eigen::Matrix4d edgeCovariance(const std::vector<cv::Point3f>& object, const cv::Mat& rvec, const cv::Mat& tvec,
                               double sigma, double depth_fraction, const Eigen::Vector3d& candidate_camera,
                               const Eigen::Isometry3d& T_body_cam, const Eigen::Matrix3d& R_world_candidate) {
  std::vector<cv::Point2f> projected;
  cv::Mat jacobian;
  cv::projectPoints(object, rvec, tvec, cv::Matx33d::eye(), cv::noArray(), projected, jacobian);
  const Eigen::Isometry3d T_cam_candidate = queryCameraFromCandidate(rvec, tvec);
  const Eigen::Matrix3d R = T_cam_candidate.linear();
  const Eigen::Vector3d t = T_cam_candidate.translation();
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < object.size(); ++i) {
    Eigen::Matrix<double, 2, 6> J;
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 6; ++c) J(r, c) = jacobian.at<double>(static_cast<int>(2 * i) + r, c);
    const Eigen::Vector3d P(object[i].x, object[i].y, object[i].z);
    Eigen::Matrix2d C = sigma * sigma * Eigen::Matrix2d::Identity();
    const Eigen::Vector3d Pc = R * P + t;
    const Eigen::Vector3d ray = P - candidate_camera;
    if (depth_fraction > 0.0 && Pc.z() > 1e-6 && ray.norm() > 1e-9) {
      Eigen::Matrix<double, 2, 3> dx_dPc;
      dx_dPc << 1.0 / Pc.z(), 0.0, -Pc.x() / (Pc.z() * Pc.z()), 0.0, 1.0 / Pc.z(), -Pc.y() / (Pc.z() * Pc.z());
      const Eigen::Vector2d along = dx_dPc * R * ray.normalized();
      const double s = depth_fraction * ray.norm();
      C += s * s * along * along.transpose();
    }
    H += J.transpose() * C.inverse() * J;
  }
  const Eigen::Matrix<double, 6, 6> pose_covariance = H.completeOrthogonalDecomposition().pseudoInverse();
  Eigen::Matrix<double, 4, 6> A;
  constexpr double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    cv::Mat r_plus = rvec.clone(), t_plus = tvec.clone(), r_minus = rvec.clone(), t_minus = tvec.clone();
    cv::Mat& plus = k < 3 ? r_plus : t_plus;
    cv::Mat& minus = k < 3 ? r_minus : t_minus;
    plus.at<double>(k % 3) += h;
    minus.at<double>(k % 3) -= h;
    Eigen::Vector4d d = edgeMeasurement(candidateQueryFromPnp(r_plus, t_plus, T_body_cam), R_world_candidate) -
                        edgeMeasurement(candidateQueryFromPnp(r_minus, t_minus, T_body_cam), R_world_candidate);
    d[3] = normalizeAngle(d[3]);
    A.col(k) = d / (2.0 * h);
  }
  const Eigen::Matrix4d covariance = A * pose_covariance * A.transpose();
  return 0.5 * (covariance + covariance.transpose());
}

}  // namespace

std::optional<VerifiedLoop> fuseDirections(const VerifiedLoop& forward, const VerifiedLoop& reverse,
                                           const Eigen::Matrix3d& R_world_query_vio,
                                           const Eigen::Matrix3d& R_world_candidate_vio, double max_chi2,
                                           double* chi2_out) {
  // The reverse measurement n = [t of Y, yaw of Y] (Y = T_query_candidate, in the query frame)
  // as a forward one m = [t of Y^-1, yaw of Y^-1] (in the candidate frame); its Jacobian by
  // central differences, Y's roll and pitch held.
  const Eigen::Isometry3d Y0 = reverse.T_candidate_query;
  const auto toForward = [&](const Eigen::Vector4d& dn) {
    Eigen::Isometry3d Y = Y0;
    Y.translation() += dn.head<3>();
    Y.linear() = R_world_query_vio.transpose() * yawRotation(dn[3]) * R_world_query_vio * Y0.linear();
    return edgeMeasurement(Y.inverse(), R_world_candidate_vio);
  };
  const Eigen::Vector4d m_reverse = toForward(Eigen::Vector4d::Zero());
  Eigen::Matrix4d B;
  constexpr double h = 1e-6;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector4d d = Eigen::Vector4d::Zero();
    d[k] = h;
    Eigen::Vector4d diff = toForward(d) - toForward(-d);
    diff[3] = normalizeAngle(diff[3]);
    B.col(k) = diff / (2.0 * h);
  }
  const Eigen::Matrix4d cov_reverse = B * reverse.covariance * B.transpose();
  const Eigen::Vector4d m_forward = edgeMeasurement(forward.T_candidate_query, R_world_candidate_vio);
  Eigen::Vector4d difference = m_reverse - m_forward;
  difference[3] = normalizeAngle(difference[3]);
  const double chi2 = difference.dot((forward.covariance + cov_reverse).ldlt().solve(difference));
  if (chi2_out) *chi2_out = chi2;
  if (!(chi2 <= max_chi2)) return std::nullopt;
  const Eigen::Matrix4d info_f = forward.covariance.inverse();
  const Eigen::Matrix4d info_r = cov_reverse.inverse();
  const Eigen::Matrix4d covariance = (info_f + info_r).inverse();
  const Eigen::Vector4d delta = covariance * (info_r * difference);  // from m_forward
  VerifiedLoop fused = forward;
  fused.covariance = 0.5 * (covariance + covariance.transpose());
  fused.T_candidate_query.translation() = forward.T_candidate_query.translation() + delta.head<3>();
  // The fused yaw as a world-z rotation of the query seen from the candidate (its roll and pitch stay).
  fused.T_candidate_query.linear() = R_world_candidate_vio.transpose() * yawRotation(delta[3]) *
                                     R_world_candidate_vio * forward.T_candidate_query.linear();
  fused.reverse_inliers = reverse.inliers;
  return fused;
}

VerificationOutcome GeometricVerifier::verify(const LoopKeyframe& query, const LoopKeyframe& candidate,
                                              const std::vector<KeyframeMatch>& matches,
                                              const Eigen::Matrix3d& R_world_query_vio,
                                              const Eigen::Matrix3d& R_world_candidate_vio) const {
  VerificationOutcome outcome;
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  std::vector<KeyframeMatch> used;
  for (const KeyframeMatch& m : matches) {
    if (!candidate.hasPoint(m.candidate)) continue;
    const Eigen::Vector3f& p = candidate.points_body[m.candidate];
    const Eigen::Vector2d& x = query.normalized[m.query];
    object.emplace_back(p.x(), p.y(), p.z());
    image.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()));
    used.push_back(m);
  }
  outcome.matches = static_cast<int>(used.size());
  // PnP needs 4 points at least; below the inlier minimum it cannot pass anyway.
  if (outcome.matches < std::max(config_.min_inliers, 4)) {
    outcome.rejection = fmt::format("{} matches with 3D points < {}", outcome.matches, config_.min_inliers);
    return outcome;
  }

  // Normalised image coordinates: identity intrinsics, no distortion.
  const cv::Matx33d K = cv::Matx33d::eye();
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const double threshold = config_.reprojection_threshold_px / config_.focal_length_px;
  const bool solved =
      cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, config_.ransac_iterations,
                         static_cast<float>(threshold), config_.ransac_confidence, inliers, cv::SOLVEPNP_EPNP);
  outcome.inliers = static_cast<int>(inliers.size());
  if (!solved || outcome.inliers < config_.min_inliers) {
    outcome.rejection = fmt::format("{} PnP inliers < {}", outcome.inliers, config_.min_inliers);
    return outcome;
  }
  // EPnP on a minimal sample is not least-squares optimal: refine on the inliers, then count
  // the inliers again with the refined pose (twice: the set can grow as the pose improves).
  std::vector<cv::Point3f> inlier_object;
  std::vector<cv::Point2f> inlier_image;
  std::vector<cv::Point2f> projected;
  for (int round = 0; round < 2; ++round) {
    inlier_object.clear();
    inlier_image.clear();
    for (const int i : inliers) {
      inlier_object.push_back(object[static_cast<std::size_t>(i)]);
      inlier_image.push_back(image[static_cast<std::size_t>(i)]);
    }
    cv::solvePnPRefineLM(inlier_object, inlier_image, K, cv::noArray(), rvec, tvec);
    cv::projectPoints(object, rvec, tvec, K, cv::noArray(), projected);
    std::vector<int> refined;
    for (std::size_t i = 0; i < object.size(); ++i) {
      const cv::Point2f d = projected[i] - image[i];
      if (d.dot(d) <= threshold * threshold) refined.push_back(static_cast<int>(i));
    }
    if (refined.size() < inliers.size()) break;  // keep the RANSAC set rather than shrink
    inliers = std::move(refined);
  }
  inlier_object.clear();
  inlier_image.clear();
  for (const int i : inliers) {
    inlier_object.push_back(object[static_cast<std::size_t>(i)]);
    inlier_image.push_back(image[static_cast<std::size_t>(i)]);
  }
  cv::solvePnPRefineLM(inlier_object, inlier_image, K, cv::noArray(), rvec, tvec);  // on the final set
  outcome.inliers = static_cast<int>(inliers.size());

  rvec.convertTo(rvec, CV_64F);
  tvec.convertTo(tvec, CV_64F);
  const Eigen::Isometry3d T_candidate_query = candidateQueryFromPnp(rvec, tvec, query.T_body_cam);
  if (!T_candidate_query.matrix().allFinite()) {
    outcome.rejection = "PnP gave a non-finite pose";
    return outcome;
  }

  // Gates. Gravity: the query's orientation implied by PnP (through the candidate's VIO
  // orientation) must tilt like the VIO says; yaw drift is common to both and cancels.
  const Eigen::Matrix3d R_world_query_pnp = R_world_candidate_vio * T_candidate_query.linear();
  const Eigen::Vector3d g_vio = R_world_query_vio.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d g_pnp = R_world_query_pnp.transpose() * Eigen::Vector3d::UnitZ();
  const double gravity_error_deg = std::acos(std::clamp(g_vio.dot(g_pnp), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  const double relative_yaw_deg =
      std::abs(normalizeAngle(yawPitchRoll(R_world_query_pnp).yaw - yawPitchRoll(R_world_candidate_vio).yaw)) * 180.0 /
      std::numbers::pi;
  const double distance = T_candidate_query.translation().norm();
  if (gravity_error_deg > config_.max_gravity_error_deg) {
    outcome.rejection = fmt::format("gravity disagrees by {:.1f} deg", gravity_error_deg);
  } else if (relative_yaw_deg > config_.max_relative_yaw_deg) {
    outcome.rejection = fmt::format("relative yaw {:.1f} deg", relative_yaw_deg);
  } else if (distance > config_.max_relative_distance_m) {
    outcome.rejection = fmt::format("relative distance {:.1f} m", distance);
  }
  if (!outcome.rejection.empty()) return outcome;

  VerifiedLoop loop;
  loop.T_candidate_query = T_candidate_query;
  {
    double squared = 0.0;
    cv::projectPoints(inlier_object, rvec, tvec, K, cv::noArray(), projected);
    for (std::size_t k = 0; k < projected.size(); ++k) {
      const cv::Point2f d = projected[k] - inlier_image[k];
      squared += d.dot(d);
    }
    // Unbiased: 2 residuals per inlier, 6 pose parameters.
    const double dof = std::max(1.0, 2.0 * static_cast<double>(inliers.size()) - 6.0);
    loop.rms_reprojection_px = std::sqrt(squared / dof) * config_.focal_length_px;
    const double sigma = std::max(loop.rms_reprojection_px, config_.min_pixel_sigma_px) / config_.focal_length_px;
    loop.covariance = edgeCovariance(inlier_object, rvec, tvec, sigma, config_.point_depth_sigma_fraction,
                                     candidate.T_body_cam.translation(), query.T_body_cam, R_world_candidate_vio);
  }
  const double sigma_m = std::sqrt(std::max(0.0, loop.covariance.topLeftCorner<3, 3>().trace()));
  if (config_.max_translation_sigma_m > 0.0 && !(sigma_m <= config_.max_translation_sigma_m)) {
    outcome.rejection = fmt::format("PnP pose too uncertain: sigma {:.3f} m > {:.3f} m", sigma_m,
                                    config_.max_translation_sigma_m);
    return outcome;
  }
  loop.matches = outcome.matches;
  loop.inliers = outcome.inliers;
  for (const int i : inliers) loop.inlier_matches.push_back(used[static_cast<std::size_t>(i)]);
  outcome.loop = std::move(loop);
  return outcome;
}

}  // namespace supervins::loop

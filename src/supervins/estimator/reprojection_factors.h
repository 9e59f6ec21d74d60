#pragma once
// Reprojection factors on inverse depth (VINS-Fusion's three cases). A feature is anchored in
// the cam0 of its first frame i by an inverse depth lambda along its normalised-plane ray; a
// factor predicts where it appears in another view and compares with the measurement there,
// on the normalised plane, whitened by sqrt_info = focal_length / feature_sigma_px.
//
// Online time offset (VINS-Fusion's model): a measurement taken with offset td_k moves with its
// image velocity, so at the current estimate td it is xy - (td - td_k) * velocity.
//
// Parameter blocks (pose blocks follow PoseManifold's lifted-Jacobian convention):
//   TwoFrameOneCam:  pose_i, pose_j, T_body_cam, lambda, td   (same camera in frames i and j)
//   TwoFrameTwoCam:  pose_i, pose_j, T_body_cam0, T_body_cam1, lambda, td   (cam0 in i, cam1 in j)
//   OneFrameTwoCam:  T_body_cam0, T_body_cam1, lambda, td   (cam0 and cam1 of the anchor frame)
//   StereoDisparity: pose_i, pose_j, T_body_cam0, T_body_cam1, lambda, td   (cam1 minus cam0 in j)

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

namespace supervins {

/// One measurement of a feature: undistorted normalised-plane point, its velocity there [1/s],
/// and the time offset td in effect when it was taken.
struct FeatureMeasurement {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double td = 0.0;
};

class ReprojectionFactorTwoFrameOneCam final : public ceres::SizedCostFunction<2, 7, 7, 7, 1, 1> {
 public:
  ReprojectionFactorTwoFrameOneCam(const FeatureMeasurement& anchor, const FeatureMeasurement& observed,
                                   double sqrt_info)
      : anchor_(anchor), observed_(observed), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  FeatureMeasurement anchor_, observed_;
  double sqrt_info_;
};

class ReprojectionFactorTwoFrameTwoCam final : public ceres::SizedCostFunction<2, 7, 7, 7, 7, 1, 1> {
 public:
  ReprojectionFactorTwoFrameTwoCam(const FeatureMeasurement& anchor, const FeatureMeasurement& observed,
                                   double sqrt_info)
      : anchor_(anchor), observed_(observed), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  FeatureMeasurement anchor_, observed_;
  double sqrt_info_;
};

class ReprojectionFactorOneFrameTwoCam final : public ceres::SizedCostFunction<2, 7, 7, 1, 1> {
 public:
  ReprojectionFactorOneFrameTwoCam(const FeatureMeasurement& anchor, const FeatureMeasurement& observed,
                                   double sqrt_info)
      : anchor_(anchor), observed_(observed), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  FeatureMeasurement anchor_, observed_;
  double sqrt_info_;
};

/// The cam1 reprojection residual in frame j minus the cam0 one in the same frame: an error that
/// both measurements share (the stereo match made from a drifted cam0 track position) cancels,
/// the stereo geometry (depth, extrinsics) stays measured.
class StereoDisparityFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 7, 1, 1> {
 public:
  StereoDisparityFactor(const FeatureMeasurement& anchor, const FeatureMeasurement& observed_cam0,
                        const FeatureMeasurement& observed_cam1, double sqrt_info)
      : cam0_(anchor, observed_cam0, sqrt_info), cam1_(anchor, observed_cam1, sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  ReprojectionFactorTwoFrameOneCam cam0_;
  ReprojectionFactorTwoFrameTwoCam cam1_;
};

}  // namespace supervins

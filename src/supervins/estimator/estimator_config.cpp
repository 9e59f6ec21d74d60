#include "supervins/estimator/estimator_config.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/estimator/estimator_options.h"

namespace supervins {

namespace {

void requireRigid(const std::string& source, const char* key, const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) throw ConfigError(source, key, "has non-finite entries");
  const Eigen::Matrix3d R = T.linear();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  // 1e-3 admits the 6-7 significant digits config files print rotations with; anything worse is
  // not a rotation and would silently skew every reprojection.
  if (orthogonality > 1e-3 || R.determinant() < 0.0) {
    throw ConfigError(source, key, fmt::format("rotation part is not a rotation (|R^T R - I| = {:.2g})", orthogonality));
  }
}

}  // namespace

void EstimatorConfig::validate(const std::string& source) const {
  if (num_cameras != 1 && num_cameras != 2) {
    throw ConfigError(source, "num_of_cam", fmt::format("must be 1 or 2, got {}", num_cameras));
  }
  if (!use_imu && num_cameras != 2) {
    throw ConfigError(source, "imu", "running without an IMU needs a stereo camera (num_of_cam: 2)");
  }
  requireRigid(source, "body_T_cam0", T_body_cam[0]);
  if (num_cameras == 2) requireRigid(source, "body_T_cam1", T_body_cam[1]);
  // Every key's own bounds, with the reasons beside them: estimator_options.cpp. Per-sample IMU
  // noise (VINS' meaning, imu_noise.h) is bounded below what would leave the IMU without
  // information (VINS-Fusion's inflated EuRoC values are 0.1, 0.01, 0.001, 0.0001); g_norm by
  // the range of Earth's gravity (9.780 .. 9.832 m/s^2) with room for a scale error (98.1 gave an
  // 868 m trajectory); max_solver_time by 1000 s, the pipeline's "no limit" of deterministic runs.
  estimatorOptionTable().check(*this, source);
  if (max_depth <= min_depth) throw ConfigError(source, "estimator.max_depth", "must be larger than estimator.min_depth");
  if (estimate_extrinsic == ExtrinsicMode::kCalibrate) {
    throw ConfigError(source, "estimate_extrinsic",
                      "2 (calibrate the camera-IMU rotation from scratch) is not supported (docs/benchmarks.md, "
                      "'Estimator options'); give body_T_cam as an initial guess and use 1 to refine it online");
  }
}

EstimatorConfig EstimatorConfig::withoutTimeBudgets() const {
  EstimatorConfig c = *this;
  constexpr double kNoTimeLimit = 1e3;  // [s] far beyond any iteration cap's run time
  c.max_solver_time = kNoTimeLimit;
  c.init.max_ba_seconds = kNoTimeLimit;
  c.init.sfm_ba_seconds = kNoTimeLimit;
  c.solver_threads = 1;
  return c;
}

}  // namespace supervins

#include "supervins/eval/synthetic_drift.h"

#include <cmath>
#include <random>

#include "supervins/common/so3.h"

namespace supervins::eval {

SyntheticTrajectories makeSyntheticDrift(const SyntheticDriftOptions& o) {
  SyntheticTrajectories out;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double dt = 1.0 / o.rate_hz;
  const auto n = static_cast<std::size_t>(o.duration_s * o.rate_hz) + 1;
  const Eigen::Quaterniond frame_q(Eigen::AngleAxisd(o.frame_yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d frame_t(o.frame_offset_m, -0.5 * o.frame_offset_m, 0.3);
  Eigen::Vector3d drift = Eigen::Vector3d::Zero();
  double yaw_drift = 0.0;
  const double step_sigma = o.position_drift_m_per_sqrt_s * std::sqrt(dt);
  const double yaw_sigma = o.yaw_drift_deg_per_sqrt_s * M_PI / 180.0 * std::sqrt(dt);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    StampedPose gt;
    gt.t = fromSeconds(1000.0 + t);
    gt.p = {3.0 * std::sin(0.21 * t), 2.0 * std::sin(0.37 * t + 0.5), 1.2 + 0.75 * std::sin(0.13 * t)};
    const Eigen::Vector3d velocity(3.0 * 0.21 * std::cos(0.21 * t), 2.0 * 0.37 * std::cos(0.37 * t + 0.5), 0.0);
    const double heading = std::atan2(velocity.y(), velocity.x());
    gt.q = Eigen::Quaterniond(Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(0.1 * std::sin(0.5 * t), Eigen::Vector3d::UnitX()));
    out.ground_truth.push_back(gt);

    drift += step_sigma * Eigen::Vector3d(normal(rng), normal(rng), 0.3 * normal(rng));
    yaw_drift += yaw_sigma * normal(rng);
    // Odometry drift: the estimate lives in a world that slowly rotates and shifts away.
    const Eigen::Quaterniond drift_q(Eigen::AngleAxisd(yaw_drift, Eigen::Vector3d::UnitZ()));
    StampedPose est;
    est.t = gt.t;
    const Eigen::Vector3d noisy = gt.p + o.position_noise_m * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d drifted = drift_q * noisy + drift;
    est.p = frame_q * drifted + frame_t;
    est.q = (frame_q * drift_q * gt.q).normalized();
    out.estimate.push_back(est);
  }
  return out;
}

}  // namespace supervins::eval

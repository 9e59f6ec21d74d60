#include "synthetic_scene.h"

#include <cmath>
#include <numbers>

#include "synthetic_descriptors.h"

namespace supervins::loop::synthetic {

Scene cylinderScene(int count, double radius, int dimension, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
  std::uniform_real_distribution<double> height(0.0, 4.0);
  Scene scene;
  for (int i = 0; i < count; ++i) {
    const double a = angle(rng);
    scene.landmarks.emplace_back(radius * std::cos(a), radius * std::sin(a), height(rng));
  }
  scene.descriptors = randomDescriptors(count, dimension, rng);
  return scene;
}

Eigen::Isometry3d forwardCamera() {
  Eigen::Matrix3d R_body_cam;
  R_body_cam.col(0) = -Eigen::Vector3d::UnitY();  // camera x
  R_body_cam.col(1) = -Eigen::Vector3d::UnitZ();  // camera y
  R_body_cam.col(2) = Eigen::Vector3d::UnitX();   // camera z (optical axis)
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_body_cam;
  T.translation() = Eigen::Vector3d(0.05, 0.0, 0.0);
  return T;
}

Eigen::Isometry3d circlePose(double radius, double angle) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = yawRotation(angle);
  T.translation() = Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle), 2.0);
  return T;
}

FourDofTransform driftAt(double t_s, double yaw_rate, const Eigen::Vector3d& velocity) {
  FourDofTransform d;
  d.yaw = yaw_rate * t_s;
  d.translation = velocity * t_s;
  return d;
}

LoopKeyframeInput observe(const Scene& scene, TimestampNs t, const Eigen::Isometry3d& T_world_body_true,
                          const Eigen::Isometry3d& T_world_body_vio, const CameraModel& camera,
                          const ObservationNoise& noise, std::mt19937_64& rng, std::vector<int>* landmarks) {
  std::normal_distribution<double> pixel_noise(0.0, noise.pixel_sigma);
  std::normal_distribution<double> point_noise(0.0, noise.point_sigma_m);
  LoopKeyframeInput kf;
  kf.t = t;
  kf.T_world_body = T_world_body_vio;
  kf.T_body_cam = forwardCamera();
  kf.image_size = {camera.width, camera.height};
  const Eigen::Isometry3d T_cam_world = (T_world_body_true * kf.T_body_cam).inverse();
  // The estimator's points live in its drifted world: truth -> body (exact) -> VIO world.
  const Eigen::Isometry3d T_vio_true = T_world_body_vio * T_world_body_true.inverse();
  std::vector<int> visible;
  for (std::size_t i = 0; i < scene.landmarks.size(); ++i) {
    const Eigen::Vector3d p = T_cam_world * scene.landmarks[i];
    if (p.z() < 1.0) continue;
    const double u = camera.focal_px * p.x() / p.z() + camera.width / 2.0;
    const double v = camera.focal_px * p.y() / p.z() + camera.height / 2.0;
    if (u < 0 || v < 0 || u >= camera.width || v >= camera.height) continue;
    visible.push_back(static_cast<int>(i));
    const double un = u + pixel_noise(rng);
    const double vn = v + pixel_noise(rng);
    kf.pixels.emplace_back(static_cast<float>(un), static_cast<float>(vn));
    kf.normalized.emplace_back((un - camera.width / 2.0) / camera.focal_px,
                               (vn - camera.height / 2.0) / camera.focal_px);
    const Eigen::Vector3d noisy =
        scene.landmarks[i] + Eigen::Vector3d(point_noise(rng), point_noise(rng), point_noise(rng));
    kf.points_world.push_back(T_vio_true * noisy);
  }
  DescriptorMatrix clean(static_cast<Eigen::Index>(visible.size()), scene.descriptors.cols());
  for (std::size_t j = 0; j < visible.size(); ++j)
    clean.row(static_cast<Eigen::Index>(j)) = scene.descriptors.row(visible[j]);
  kf.descriptors = perturbed(clean, noise.descriptor_sigma, rng);
  if (landmarks != nullptr) *landmarks = visible;
  return kf;
}

double positionRmse(const Trajectory& estimate, const Trajectory& truth) {
  double sum = 0.0;
  for (std::size_t i = 0; i < estimate.size(); ++i) sum += (estimate[i].p - truth[i].p).squaredNorm();
  return std::sqrt(sum / static_cast<double>(estimate.size()));
}

}  // namespace supervins::loop::synthetic

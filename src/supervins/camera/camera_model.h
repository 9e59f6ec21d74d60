#pragma once
// Camera projection models. A model maps points in the camera frame (x right, y down, z
// forward) to pixels and pixels back to viewing rays, with analytic Jacobians.
//
// The estimator works on the undistorted normalised plane (lift once per observation), so only
// the front end, the simulator and tests call these per pixel; a virtual interface is cheap
// enough there and keeps the models interchangeable.

#include <memory>
#include <string>

#include <Eigen/Core>

namespace supervins::camera {

class CameraModel {
 public:
  virtual ~CameraModel() = default;

  int width() const { return width_; }
  int height() const { return height_; }
  /// fx, fy, cx, cy
  const Eigen::Vector4d& intrinsics() const { return intrinsics_; }
  virtual std::string name() const = 0;

  /// Projects a camera-frame point to pixels. Returns false (and leaves `uv` unspecified) when
  /// the point cannot be imaged by this model (behind a pinhole camera, or at the centre of
  /// projection). With `jacobian`, fills d(uv)/d(p_c).
  virtual bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                       Eigen::Matrix<double, 2, 3>* jacobian = nullptr) const = 0;

  /// The viewing ray of a pixel, as a unit vector in the camera frame.
  virtual Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const = 0;

  /// The pixel on the undistorted normalised plane (x/z, y/z); valid for rays with z > 0.
  Eigen::Vector2d liftToNormalizedPlane(const Eigen::Vector2d& uv) const {
    const Eigen::Vector3d ray = unproject(uv);
    return ray.head<2>() / ray.z();
  }

  bool isInImage(const Eigen::Vector2d& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= width_ - 1 - border && uv.y() <= height_ - 1 - border;
  }

 protected:
  CameraModel(int width, int height, const Eigen::Vector4d& intrinsics)
      : width_(width), height_(height), intrinsics_(intrinsics) {}

  int width_;
  int height_;
  Eigen::Vector4d intrinsics_;
};

}  // namespace supervins::camera

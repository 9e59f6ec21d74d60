#include "supervins/loop/loop_keyframe.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins::loop {

std::size_t LoopKeyframe::pointCount() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < points_body.size(); ++i) n += hasPoint(i) ? 1 : 0;
  return n;
}

std::size_t LoopKeyframe::memoryBytes() const {
  return sizeof(*this) + pixels.capacity() * sizeof(Eigen::Vector2f) + normalized.capacity() * sizeof(Eigen::Vector2d) +
         descriptors.memoryBytes() +
         points_body.capacity() * sizeof(Eigen::Vector3f);
}

LoopKeyframe makeLoopKeyframe(const LoopKeyframeInput& input, int dimension, DescriptorStorage storage) {
  const auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("loop keyframe at t = {}: {}", formatSeconds(input.t), what));
  };
  const std::size_t n = input.normalized.size();
  if (input.pixels.size() != n || input.points_world.size() != n ||
      static_cast<std::size_t>(input.descriptors.rows()) != n) {
    fail(fmt::format("{} normalised points, {} pixels, {} descriptors and {} 3D points: one of each per feature", n,
                     input.pixels.size(), input.descriptors.rows(), input.points_world.size()));
  }
  if (n > 0 && input.descriptors.cols() != dimension) {
    fail(fmt::format("{}-d descriptors, {}-d expected", input.descriptors.cols(), dimension));
  }
  if (!input.descriptors.allFinite()) fail("descriptors contain NaN or infinite values");
  if (!input.T_world_body.matrix().allFinite() || !input.T_body_cam.matrix().allFinite()) fail("pose is not finite");
  for (std::size_t i = 0; i < n; ++i) {
    if (!input.normalized[i].allFinite() || !input.pixels[i].allFinite())
      fail(fmt::format("feature {} is not finite", i));
  }

  LoopKeyframe kf;
  kf.t = input.t;
  kf.T_body_cam = input.T_body_cam;
  kf.image_size = input.image_size;
  kf.pixels = input.pixels;
  kf.normalized = input.normalized;
  if (n > 0) {
    kf.descriptors = CompactDescriptors::fromFloat(input.descriptors, storage);
  } else {
    kf.descriptors = CompactDescriptors::fromFloat(DescriptorMatrix(0, dimension), storage);
  }
  kf.points_body.resize(n);
  const Eigen::Isometry3d T_body_world = input.T_world_body.inverse();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = input.points_world[i];
    kf.points_body[i] = p.allFinite() ? Eigen::Vector3f((T_body_world * p).cast<float>())
                                      : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  }
  return kf;
}

}  // namespace supervins::loop

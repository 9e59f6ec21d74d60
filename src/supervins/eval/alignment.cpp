#include "supervins/eval/alignment.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace supervins::eval {

AlignmentKind parseAlignmentKind(const std::string& name) {
  if (name == "none") return AlignmentKind::kNone;
  if (name == "se3") return AlignmentKind::kSe3;
  if (name == "sim3") return AlignmentKind::kSim3;
  if (name == "posyaw") return AlignmentKind::kPositionYaw;
  throw std::invalid_argument(fmt::format("unknown alignment '{}' (use se3, sim3, posyaw or none)", name));
}

std::string toString(AlignmentKind kind) {
  switch (kind) {
    case AlignmentKind::kNone:
      return "none";
    case AlignmentKind::kSe3:
      return "se3";
    case AlignmentKind::kSim3:
      return "sim3";
    case AlignmentKind::kPositionYaw:
      return "posyaw";
  }
  return "?";
}

namespace {

Eigen::Matrix3Xd toMatrix(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = points[i];
  return m;
}

// Rotation about z and translation minimising sum |g - (Rz e + t)|^2. With centred points the
// cost is -cos(yaw) A - sin(yaw) B + const, A = sum(gx ex + gy ey), B = sum(gy ex - gx ey).
Alignment alignPositionYaw(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& gt) {
  const Eigen::Vector3d mean_est = est.rowwise().mean();
  const Eigen::Vector3d mean_gt = gt.rowwise().mean();
  double a = 0.0;
  double b = 0.0;
  for (Eigen::Index i = 0; i < est.cols(); ++i) {
    const Eigen::Vector3d e = est.col(i) - mean_est;
    const Eigen::Vector3d g = gt.col(i) - mean_gt;
    a += g.x() * e.x() + g.y() * e.y();
    b += g.y() * e.x() - g.x() * e.y();
  }
  Alignment alignment;
  alignment.kind = AlignmentKind::kPositionYaw;
  alignment.rotation = Eigen::AngleAxisd(std::atan2(b, a), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  alignment.translation = mean_gt - alignment.rotation * mean_est;
  return alignment;
}

}  // namespace

Alignment alignPositions(const std::vector<Eigen::Vector3d>& estimate, const std::vector<Eigen::Vector3d>& ground_truth,
                         AlignmentKind kind) {
  if (estimate.size() != ground_truth.size())
    throw std::invalid_argument("alignment needs the same number of estimate and ground-truth positions");
  Alignment alignment;
  alignment.kind = kind;
  if (kind == AlignmentKind::kNone) return alignment;
  const std::size_t needed = kind == AlignmentKind::kPositionYaw ? 2 : 3;
  if (estimate.size() < needed)
    throw std::invalid_argument(fmt::format("{} alignment needs at least {} associated poses, got {}", toString(kind),
                                            needed, estimate.size()));
  const Eigen::Matrix3Xd est = toMatrix(estimate);
  const Eigen::Matrix3Xd gt = toMatrix(ground_truth);
  if (kind == AlignmentKind::kPositionYaw) return alignPositionYaw(est, gt);

  if (kind == AlignmentKind::kSim3 && (est.colwise() - est.rowwise().mean()).squaredNorm() < 1e-24)
    throw std::invalid_argument("sim3 alignment is undefined: all estimate positions coincide");
  // Dynamic-size matrices: with fixed 3-row inputs GCC 12 flags a vectorised load inside
  // Eigen::umeyama as reading past a Vector3d (a -Warray-bounds false positive on Eigen 3.4).
  const Eigen::MatrixXd T = Eigen::umeyama(Eigen::MatrixXd(est), Eigen::MatrixXd(gt), kind == AlignmentKind::kSim3);
  const Eigen::Matrix3d sR = T.topLeftCorner(3, 3);
  alignment.scale = kind == AlignmentKind::kSim3 ? std::cbrt(sR.determinant()) : 1.0;
  alignment.rotation = sR / alignment.scale;
  alignment.translation = T.topRightCorner(3, 1);
  return alignment;
}

}  // namespace supervins::eval

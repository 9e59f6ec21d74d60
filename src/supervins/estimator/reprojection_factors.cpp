#include "supervins/estimator/reprojection_factors.h"

#include <array>

#include <Eigen/Geometry>

#include "supervins/common/so3.h"

namespace supervins {

namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;
using RowJacobian2x7 = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;

struct Rigid {
  Vector3 t;
  Matrix3 R;
  explicit Rigid(const double* x) : t(x[0], x[1], x[2]), R(Eigen::Map<const Eigen::Quaterniond>(x + 3).toRotationMatrix()) {}
};

// The chain shared by all three factors:
//   p_ci = (anchor.xy - (td - anchor.td) anchor.vel, 1) / lambda     (anchor camera a, frame i)
//   p_bi = R_a p_ci + t_a,   p_w = R_i p_bi + P_i,   p_bj = R_j^T (p_w - P_j)
//   p_cj = R_b^T (p_bj - t_b)                                         (observing camera b, frame j)
// With right perturbations: d p_w / d theta_i = -R_i [p_bi]x, d p_bj / d theta_j = [p_bj]x,
// d p_cj / d theta_b = [p_cj]x, d p_bi / d theta_a = -R_a [p_ci]x. In the one-frame case frame
// i is frame j and the world step drops out (R_i = R_j, P_i = P_j cancel).
struct Chain {
  Vector3 p_ci, p_bi, p_bj, p_cj;
  Vector3 ray_i;               // anchor ray at the current td (homogeneous, z = 1)
  Eigen::Vector2d observed;    // measurement at the current td
  Eigen::Matrix<double, 2, 3> reduce;  // sqrt_info * d(normalised projection) / d p_cj
};

void evaluateChain(const FeatureMeasurement& anchor, const FeatureMeasurement& observed, double sqrt_info,
                   const Rigid* frame_i, const Rigid* frame_j, const Rigid& cam_a, const Rigid& cam_b, double lambda,
                   double td, Chain& c, double* residuals) {
  c.ray_i << anchor.xy - (td - anchor.td) * anchor.velocity, 1.0;
  c.observed = observed.xy - (td - observed.td) * observed.velocity;
  c.p_ci = c.ray_i / lambda;
  c.p_bi = cam_a.R * c.p_ci + cam_a.t;
  if (frame_i != nullptr) {
    const Vector3 p_w = frame_i->R * c.p_bi + frame_i->t;
    c.p_bj = frame_j->R.transpose() * (p_w - frame_j->t);
  } else {
    c.p_bj = c.p_bi;
  }
  c.p_cj = cam_b.R.transpose() * (c.p_bj - cam_b.t);
  const double z = c.p_cj.z();
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info * (c.p_cj.head<2>() / z - c.observed);
  c.reduce << 1.0 / z, 0.0, -c.p_cj.x() / (z * z), 0.0, 1.0 / z, -c.p_cj.y() / (z * z);
  c.reduce *= sqrt_info;
}

void setPoseJacobian(double* out, const Eigen::Matrix<double, 2, 6>& J) {
  Eigen::Map<RowJacobian2x7> M(out);
  M.leftCols<6>() = J;
  M.col(6).setZero();
}

}  // namespace

bool ReprojectionFactorTwoFrameOneCam::Evaluate(double const* const* parameters, double* residuals,
                                                double** jacobians) const {
  const Rigid frame_i(parameters[0]), frame_j(parameters[1]), cam(parameters[2]);
  const double lambda = parameters[3][0];
  const double td = parameters[4][0];
  Chain c;
  evaluateChain(anchor_, observed_, sqrt_info_, &frame_i, &frame_j, cam, cam, lambda, td, c, residuals);
  if (jacobians == nullptr) return true;

  const Matrix3 Rc_T_Rj_T = cam.R.transpose() * frame_j.R.transpose();
  const Matrix3 M_w = Rc_T_Rj_T * frame_i.R;  // d p_cj / d p_bi
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = Rc_T_Rj_T;
    A.rightCols<3>() = -M_w * so3::skew(c.p_bi);
    setPoseJacobian(jacobians[0], c.reduce * A);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = -Rc_T_Rj_T;
    A.rightCols<3>() = cam.R.transpose() * so3::skew(c.p_bj);
    setPoseJacobian(jacobians[1], c.reduce * A);
  }
  if (jacobians[2] != nullptr) {
    // The camera is both the anchor (a) and the observer (b): the two contributions add.
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = M_w - cam.R.transpose();
    A.rightCols<3>() = -M_w * cam.R * so3::skew(c.p_ci) + so3::skew(c.p_cj);
    setPoseJacobian(jacobians[2], c.reduce * A);
  }
  const Matrix3 M = M_w * cam.R;  // d p_cj / d p_ci
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[3]} = c.reduce * M * (-c.p_ci / lambda);
  }
  if (jacobians[4] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[4]} =
        c.reduce * M * (-Vector3(anchor_.velocity.x(), anchor_.velocity.y(), 0.0) / lambda) +
        sqrt_info_ * observed_.velocity;
  }
  return true;
}

bool ReprojectionFactorTwoFrameTwoCam::Evaluate(double const* const* parameters, double* residuals,
                                                double** jacobians) const {
  const Rigid frame_i(parameters[0]), frame_j(parameters[1]), cam_a(parameters[2]), cam_b(parameters[3]);
  const double lambda = parameters[4][0];
  const double td = parameters[5][0];
  Chain c;
  evaluateChain(anchor_, observed_, sqrt_info_, &frame_i, &frame_j, cam_a, cam_b, lambda, td, c, residuals);
  if (jacobians == nullptr) return true;

  const Matrix3 Rb_T_Rj_T = cam_b.R.transpose() * frame_j.R.transpose();
  const Matrix3 M_w = Rb_T_Rj_T * frame_i.R;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = Rb_T_Rj_T;
    A.rightCols<3>() = -M_w * so3::skew(c.p_bi);
    setPoseJacobian(jacobians[0], c.reduce * A);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = -Rb_T_Rj_T;
    A.rightCols<3>() = cam_b.R.transpose() * so3::skew(c.p_bj);
    setPoseJacobian(jacobians[1], c.reduce * A);
  }
  if (jacobians[2] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = M_w;
    A.rightCols<3>() = -M_w * cam_a.R * so3::skew(c.p_ci);
    setPoseJacobian(jacobians[2], c.reduce * A);
  }
  if (jacobians[3] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = -cam_b.R.transpose();
    A.rightCols<3>() = so3::skew(c.p_cj);
    setPoseJacobian(jacobians[3], c.reduce * A);
  }
  const Matrix3 M = M_w * cam_a.R;
  if (jacobians[4] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[4]} = c.reduce * M * (-c.p_ci / lambda);
  }
  if (jacobians[5] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[5]} =
        c.reduce * M * (-Vector3(anchor_.velocity.x(), anchor_.velocity.y(), 0.0) / lambda) +
        sqrt_info_ * observed_.velocity;
  }
  return true;
}

bool ReprojectionFactorOneFrameTwoCam::Evaluate(double const* const* parameters, double* residuals,
                                                double** jacobians) const {
  const Rigid cam_a(parameters[0]), cam_b(parameters[1]);
  const double lambda = parameters[2][0];
  const double td = parameters[3][0];
  Chain c;
  evaluateChain(anchor_, observed_, sqrt_info_, nullptr, nullptr, cam_a, cam_b, lambda, td, c, residuals);
  if (jacobians == nullptr) return true;

  const Matrix3 Rb_T = cam_b.R.transpose();
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = Rb_T;
    A.rightCols<3>() = -Rb_T * cam_a.R * so3::skew(c.p_ci);
    setPoseJacobian(jacobians[0], c.reduce * A);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = -Rb_T;
    A.rightCols<3>() = so3::skew(c.p_cj);
    setPoseJacobian(jacobians[1], c.reduce * A);
  }
  const Matrix3 M = Rb_T * cam_a.R;
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[2]} = c.reduce * M * (-c.p_ci / lambda);
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[3]} =
        c.reduce * M * (-Vector3(anchor_.velocity.x(), anchor_.velocity.y(), 0.0) / lambda) +
        sqrt_info_ * observed_.velocity;
  }
  return true;
}

bool StereoDisparityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  // Blocks: pose_i, pose_j, cam0, cam1, lambda, td; the cam0 factor has all of them but cam1.
  constexpr int kCam0Blocks[5] = {0, 1, 2, 4, 5};
  constexpr int kBlockEntries[5] = {14, 14, 14, 2, 2};  // 2 residuals x block size
  const double* cam0_parameters[5];
  std::array<std::array<double, 14>, 5> j0{};
  std::array<double*, 5> j0_out{};
  for (int k = 0; k < 5; ++k) {
    cam0_parameters[k] = parameters[kCam0Blocks[k]];
    if (jacobians != nullptr && jacobians[kCam0Blocks[k]] != nullptr) j0_out[k] = j0[k].data();
  }
  double r0[2];
  if (!cam1_.Evaluate(parameters, residuals, jacobians)) return false;
  if (!cam0_.Evaluate(cam0_parameters, r0, jacobians != nullptr ? j0_out.data() : nullptr)) return false;
  residuals[0] -= r0[0];
  residuals[1] -= r0[1];
  if (jacobians == nullptr) return true;
  for (int k = 0; k < 5; ++k) {
    double* J = jacobians[kCam0Blocks[k]];
    if (J == nullptr) continue;
    for (int e = 0; e < kBlockEntries[k]; ++e) J[e] -= j0[k][e];
  }
  return true;
}

}  // namespace supervins

#include "supervins/estimator/window_sfm.h"

#include <cmath>
#include <cstdio>

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/rotation.h>
#include <ceres/solver.h>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/SVD>

namespace supervins {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

bool relativePoseFivePoint(const std::vector<std::pair<Vector2d, Vector2d>>& corr, const SfmOptions& options,
                           Matrix3d& R, Vector3d& t, int* inliers) {
  if (corr.size() < 8) return false;
  std::vector<cv::Point2d> a, b;
  a.reserve(corr.size());
  b.reserve(corr.size());
  for (const auto& [pa, pb] : corr) {
    a.emplace_back(pa.x(), pa.y());
    b.emplace_back(pb.x(), pb.y());
  }
  cv::Mat mask;
  // Normalised coordinates: focal 1, principal point 0.
  const cv::Mat E = cv::findEssentialMat(a, b, 1.0, cv::Point2d(0.0, 0.0), cv::RANSAC, 0.999, options.ransac_threshold, mask);
  if (E.rows != 3 || E.cols != 3) return false;  // degenerate or several solutions stacked
  cv::Mat R_cv, t_cv;
  const int good = cv::recoverPose(E, a, b, R_cv, t_cv, 1.0, cv::Point2d(0.0, 0.0), mask);
  if (inliers != nullptr) *inliers = good;
  if (good < options.min_inliers) return false;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(t_cv, t);
  return R.allFinite() && t.allFinite();
}

namespace {

// World-to-camera poses (x_c = R x_w + t) during the reconstruction.
struct CameraPose {
  Matrix3d R = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
  bool known = false;
};

bool triangulateDlt(const CameraPose& a, const CameraPose& b, const Vector2d& xa, const Vector2d& xb, Vector3d& X) {
  Eigen::Matrix4d A;
  Eigen::Matrix<double, 3, 4> Pa, Pb;
  Pa << a.R, a.t;
  Pb << b.R, b.t;
  A.row(0) = xa.x() * Pa.row(2) - Pa.row(0);
  A.row(1) = xa.y() * Pa.row(2) - Pa.row(1);
  A.row(2) = xb.x() * Pb.row(2) - Pb.row(0);
  A.row(3) = xb.y() * Pb.row(2) - Pb.row(1);
  const Eigen::Vector4d h = Eigen::JacobiSVD<Eigen::Matrix4d>(A, Eigen::ComputeFullV).matrixV().col(3);
  if (std::abs(h.w()) < 1e-12) return false;
  X = h.head<3>() / h.w();
  return (a.R * X + a.t).z() > 0.0 && (b.R * X + b.t).z() > 0.0;
}

void triangulatePair(int fa, int fb, const std::vector<CameraPose>& poses, std::vector<SfmTrack>& tracks) {
  for (SfmTrack& tr : tracks) {
    if (tr.triangulated) continue;
    const Vector2d* xa = nullptr;
    const Vector2d* xb = nullptr;
    for (const auto& [f, x] : tr.observations) {
      if (f == fa) xa = &x;
      if (f == fb) xb = &x;
    }
    if (xa == nullptr || xb == nullptr) continue;
    Vector3d X;
    if (triangulateDlt(poses[fa], poses[fb], *xa, *xb, X)) {
      tr.point = X;
      tr.triangulated = true;
    }
  }
}

bool solveFramePnP(int frame, CameraPose& pose, const std::vector<SfmTrack>& tracks, const SfmOptions& options) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const SfmTrack& tr : tracks) {
    if (!tr.triangulated) continue;
    for (const auto& [f, x] : tr.observations) {
      if (f != frame) continue;
      object.emplace_back(tr.point.x(), tr.point.y(), tr.point.z());
      image.emplace_back(x.x(), x.y());
    }
  }
  if (static_cast<int>(object.size()) < options.min_pnp_points) return false;
  cv::Mat R_cv, rvec, tvec;
  cv::eigen2cv(pose.R, R_cv);
  cv::Rodrigues(R_cv, rvec);
  cv::eigen2cv(pose.t, tvec);
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  if (!cv::solvePnP(object, image, K, cv::Mat(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) return false;
  cv::Rodrigues(rvec, R_cv);
  cv::cv2eigen(R_cv, pose.R);
  cv::cv2eigen(tvec, pose.t);
  pose.known = pose.R.allFinite() && pose.t.allFinite();
  return pose.known;
}

// Bundle adjustment residual: the normalised-plane reprojection of a world point in a camera
// whose world-to-camera pose is (q, t). Auto-differentiated (initialisation only, small).
struct BundleResidual {
  Vector2d x;
  template <typename T>
  bool operator()(const T* q, const T* t, const T* X, T* r) const {
    const Eigen::Quaternion<T> rot(q[3], q[0], q[1], q[2]);
    const Eigen::Matrix<T, 3, 1> p = rot * Eigen::Matrix<T, 3, 1>(X[0], X[1], X[2]) +
                                     Eigen::Matrix<T, 3, 1>(t[0], t[1], t[2]);
    r[0] = p.x() / p.z() - T(x.x());
    r[1] = p.y() / p.z() - T(x.y());
    return true;
  }
};

/// Every window frame's pose by PnP outward from the reference pair, triangulating as it goes,
/// then the tracks still without a point from their first and last views.
bool posesAndPoints(int reference, int last, std::vector<CameraPose>& poses, std::vector<SfmTrack>& tracks,
                    const SfmOptions& options, std::string& failure) {
  triangulatePair(reference, last, poses, tracks);
  for (int i = reference + 1; i < last; ++i) {
    poses[i] = poses[i - 1];
    if (!solveFramePnP(i, poses[i], tracks, options)) {
      failure = fmt::format("SfM: PnP failed for window frame {}", i);
      return false;
    }
    triangulatePair(i, last, poses, tracks);
  }
  for (int i = reference + 1; i < last; ++i) triangulatePair(reference, i, poses, tracks);
  for (int i = reference - 1; i >= 0; --i) {
    poses[i] = poses[i + 1];
    if (!solveFramePnP(i, poses[i], tracks, options)) {
      failure = fmt::format("SfM: PnP failed for window frame {}", i);
      return false;
    }
    triangulatePair(i, reference, poses, tracks);
  }
  for (SfmTrack& tr : tracks) {
    if (tr.triangulated || tr.observations.size() < 2) continue;
    Vector3d X;
    const auto& a = tr.observations.front();
    const auto& b = tr.observations.back();
    if (triangulateDlt(poses[a.first], poses[b.first], a.second, b.second, X)) {
      tr.point = X;
      tr.triangulated = true;
    }
  }
  return true;
}

/// Bundle adjustment; the gauge (7 DoF) is fixed by frame `reference` and the newest frame's
/// position (scale). Fills the result's camera poses (not `ok`).
bool bundleAdjust(int num_frames, int reference, int last, const std::vector<CameraPose>& poses,
                  std::vector<SfmTrack>& tracks, const SfmOptions& options, SfmResult& result) {
  std::vector<Eigen::Vector4d> q(num_frames);
  std::vector<Vector3d> tv(num_frames);
  ceres::EigenQuaternionManifold quaternion_manifold;
  for (int k = 0; k < num_frames; ++k) {
    const Eigen::Quaterniond qk(poses[k].R);
    q[k] = qk.coeffs();
    tv[k] = poses[k].t;
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ba(problem_options);
  for (int k = 0; k < num_frames; ++k) {
    ba.AddParameterBlock(q[k].data(), 4, &quaternion_manifold);
    ba.AddParameterBlock(tv[k].data(), 3);
  }
  ba.SetParameterBlockConstant(q[reference].data());
  ba.SetParameterBlockConstant(tv[reference].data());
  ba.SetParameterBlockConstant(tv[last].data());
  int residuals = 0;
  for (SfmTrack& tr : tracks) {
    if (!tr.triangulated) continue;
    for (const auto& [f, x] : tr.observations) {
      ba.AddResidualBlock(new ceres::AutoDiffCostFunction<BundleResidual, 2, 4, 3, 3>(new BundleResidual{x}), nullptr,
                          q[f].data(), tv[f].data(), tr.point.data());
      ++residuals;
    }
  }
  if (residuals == 0) {
    result.failure = "SfM: no triangulated points";
    return false;
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = options.max_ba_iterations;
  so.max_solver_time_in_seconds = options.max_ba_seconds;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &ba, &summary);
  // VINS accepts convergence or a small final cost (sum of squared normalised-plane errors).
  if (summary.termination_type != ceres::CONVERGENCE && summary.final_cost > 5e-3) {
    result.failure = fmt::format("SfM: bundle adjustment did not converge (cost {:.3g})", summary.final_cost);
    return false;
  }
  result.R_ref_cam.resize(num_frames);
  result.p_ref_cam.resize(num_frames);
  for (int k = 0; k < num_frames; ++k) {
    const Matrix3d R_cw = Eigen::Quaterniond(q[k][3], q[k][0], q[k][1], q[k][2]).normalized().toRotationMatrix();
    result.R_ref_cam[k] = R_cw.transpose();
    result.p_ref_cam[k] = -R_cw.transpose() * tv[k];
  }
  return true;
}

}  // namespace

SfmResult reconstructWindow(int num_frames, int reference, const Matrix3d& R, const Vector3d& t,
                            std::vector<SfmTrack>& tracks, const SfmOptions& options) {
  SfmResult result;
  const int last = num_frames - 1;
  std::vector<CameraPose> poses(num_frames);
  poses[reference].known = true;
  poses[last] = CameraPose{R, t, true};
  for (SfmTrack& tr : tracks) tr.triangulated = false;

  if (!posesAndPoints(reference, last, poses, tracks, options, result.failure)) return result;
  if (!bundleAdjust(num_frames, reference, last, poses, tracks, options, result)) return result;
  result.ok = true;
  return result;
}

}  // namespace supervins

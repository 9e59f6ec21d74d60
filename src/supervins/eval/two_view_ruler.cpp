#include "supervins/eval/two_view_ruler.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace supervins::eval {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

double angleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.normalized().dot(b.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * kRadToDeg;
}

Eigen::Matrix3d expSo3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

/// Sampson residuals [normalised units] of the correspondences under E = [t]x R.
void sampsonResiduals(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const std::vector<Eigen::Vector2d>& x0,
                      const std::vector<Eigen::Vector2d>& x1, const std::vector<int>& use, Eigen::VectorXd& r) {
  const Eigen::Matrix3d E = skew(t) * R;
  r.resize(static_cast<Eigen::Index>(use.size()));
  for (std::size_t k = 0; k < use.size(); ++k) {
    const auto i = static_cast<std::size_t>(use[k]);
    const Eigen::Vector3d h0(x0[i].x(), x0[i].y(), 1.0);
    const Eigen::Vector3d h1(x1[i].x(), x1[i].y(), 1.0);
    const Eigen::Vector3d Ex0 = E * h0;
    const Eigen::Vector3d Etx1 = E.transpose() * h1;
    const double d = std::sqrt(Ex0.head<2>().squaredNorm() + Etx1.head<2>().squaredNorm());
    r[static_cast<Eigen::Index>(k)] = d > 0.0 ? h1.dot(Ex0) / d : 0.0;
  }
}

/// Levenberg-Marquardt on the Sampson error of the RANSAC inliers, from recoverPose's pose:
/// RANSAC's essential matrix comes from one minimal sample, and its noise would swamp the
/// differences between front ends that the ruler is for. R is updated as R exp(dr), the unit t
/// along two directions orthogonal to it; numeric Jacobian (5 parameters).
void refinePose(const std::vector<Eigen::Vector2d>& x0, const std::vector<Eigen::Vector2d>& x1,
                const std::vector<int>& use, Eigen::Matrix3d& R, Eigen::Vector3d& t) {
  if (use.size() < 6) return;
  t.normalize();
  Eigen::VectorXd r, r_step;
  sampsonResiduals(R, t, x0, x1, use, r);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  const auto apply = [](const Eigen::Matrix3d& R0, const Eigen::Vector3d& t0, const Eigen::Matrix<double, 5, 1>& d,
                        Eigen::Matrix3d& R1, Eigen::Vector3d& t1) {
    Eigen::Vector3d a = t0.unitOrthogonal();
    const Eigen::Vector3d b = t0.cross(a);
    R1 = R0 * expSo3(d.head<3>());
    t1 = (t0 + d[3] * a + d[4] * b).normalized();
  };
  for (int iteration = 0; iteration < 30; ++iteration) {
    Eigen::MatrixXd J(r.size(), 5);
    constexpr double kStep = 1e-7;
    for (int p = 0; p < 5; ++p) {
      Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
      Eigen::Matrix3d Rp, Rm;
      Eigen::Vector3d tp, tm;
      Eigen::VectorXd rp, rm;
      d[p] = kStep;
      apply(R, t, d, Rp, tp);
      d[p] = -kStep;
      apply(R, t, d, Rm, tm);
      sampsonResiduals(Rp, tp, x0, x1, use, rp);
      sampsonResiduals(Rm, tm, x0, x1, use, rm);
      J.col(p) = (rp - rm) / (2.0 * kStep);
    }
    const Eigen::Matrix<double, 5, 5> H = J.transpose() * J;
    const Eigen::Matrix<double, 5, 1> g = J.transpose() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, 5, 5> A = H;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 5, 1> d = -A.ldlt().solve(g);
      Eigen::Matrix3d R1;
      Eigen::Vector3d t1;
      apply(R, t, d, R1, t1);
      sampsonResiduals(R1, t1, x0, x1, use, r_step);
      const double c = r_step.squaredNorm();
      if (c < cost) {
        const bool converged = cost - c < 1e-12 * cost;
        R = R1;
        t = t1;
        r = r_step;
        cost = c;
        lambda = std::max(lambda * 0.1, 1e-9);
        improved = true;
        if (converged) return;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) return;
  }
}

}  // namespace

std::optional<Eigen::Isometry3d> interpolatePose(const Trajectory& trajectory, TimestampNs t) {
  if (trajectory.empty() || t < trajectory.front().t || t > trajectory.back().t) return std::nullopt;
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), t,
                                      [](const StampedPose& p, TimestampNs time) { return p.t < time; });
  if (after->t == t || after == trajectory.begin()) return after->isometry();
  const StampedPose& b = *after;
  const StampedPose& a = *(after - 1);
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = a.q.normalized().slerp(s, b.q.normalized()).toRotationMatrix();
  T.translation() = (1.0 - s) * a.p + s * b.p;
  return T;
}

double symmetricEpipolarDistance(const Eigen::Matrix3d& E, const Eigen::Vector2d& x0, const Eigen::Vector2d& x1) {
  const Eigen::Vector3d h0(x0.x(), x0.y(), 1.0);
  const Eigen::Vector3d h1(x1.x(), x1.y(), 1.0);
  const Eigen::Vector3d line_in_1 = E * h0;              // where x1 should lie
  const Eigen::Vector3d line_in_0 = E.transpose() * h1;  // where x0 should lie
  const double residual = std::abs(h1.dot(line_in_1));
  const double n1 = line_in_1.head<2>().norm();
  const double n0 = line_in_0.head<2>().norm();
  if (n1 <= 0.0 || n0 <= 0.0) return std::numeric_limits<double>::infinity();
  return std::max(residual / n1, residual / n0);
}

TwoViewScore scoreTwoView(const std::vector<Eigen::Vector2d>& x0, const std::vector<Eigen::Vector2d>& x1,
                          const Eigen::Isometry3d& T_B_A, double focal_px, const TwoViewOptions& options) {
  if (x0.size() != x1.size()) throw std::invalid_argument("scoreTwoView: x0 and x1 differ in size");
  if (!(focal_px > 0.0)) throw std::invalid_argument("scoreTwoView: focal_px must be positive");
  TwoViewScore score;
  score.correspondences = static_cast<int>(x0.size());
  const Eigen::Matrix3d R_true = T_B_A.linear();
  const Eigen::Vector3d t_true = T_B_A.translation();
  score.baseline_m = t_true.norm();  // |t_B_A| = distance between the centres
  score.true_rotation_deg = Eigen::AngleAxisd(R_true).angle() * kRadToDeg;
  const bool observable = score.baseline_m >= options.min_baseline_m;
  if (observable) score.translation_error_deg = 180.0;  // until a pose is found

  // Precision against the ground-truth epipolar geometry (x1^T [t]x R x0 = 0).
  if (!x0.empty()) {
    const Eigen::Matrix3d E_true = skew(t_true) * R_true;
    const double correct = options.correct_px / focal_px;
    for (std::size_t k = 0; k < x0.size(); ++k)
      if (symmetricEpipolarDistance(E_true, x0[k], x1[k]) <= correct) ++score.correct;
    score.precision = static_cast<double>(score.correct) / static_cast<double>(x0.size());
  }

  if (x0.size() < 5) return score;
  std::vector<cv::Point2d> p0(x0.size()), p1(x1.size());
  for (std::size_t k = 0; k < x0.size(); ++k) {
    p0[k] = {x0[k].x(), x0[k].y()};
    p1[k] = {x1[k].x(), x1[k].y()};
  }
  cv::Mat inliers;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  const cv::Mat E = cv::findEssentialMat(p0, p1, K, cv::RANSAC, options.ransac_confidence,
                                         options.ransac_threshold_px / focal_px, 1000, inliers);
  if (E.empty() || E.cols != 3 || E.rows < 3) return score;
  // Degenerate samples can give several stacked solutions; RANSAC's best is the first.
  score.ransac_inliers = cv::countNonZero(inliers);
  cv::Mat R_cv, t_cv;
  const cv::Mat E_best = E.rowRange(0, 3).clone();
  // recoverPose's short overload drops points farther than 50 baselines as "at infinity" before
  // its cheirality vote; at VIO gaps (a few cm of baseline, metres of depth) that is every point,
  // and the vote then picks one of the four poses at random. Keep them all.
  constexpr double kNoDistanceLimit = 1e12;
  cv::Mat cheirality = inliers.clone();  // recoverPose narrows its mask to the points it triangulates in front
  cv::recoverPose(E_best, p0, p1, K, R_cv, t_cv, kNoDistanceLimit, cheirality);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(t_cv, t);
  std::vector<int> use;
  for (int k = 0; k < inliers.rows; ++k)
    if (inliers.at<std::uint8_t>(k) != 0) use.push_back(k);  // RANSAC's inliers
  refinePose(x0, x1, use, R, t);
  score.pose_found = true;
  score.rotation_error_deg = Eigen::AngleAxisd(R.transpose() * R_true).angle() * kRadToDeg;
  if (observable) score.translation_error_deg = angleBetweenDeg(t, t_true);
  return score;
}

}  // namespace supervins::eval

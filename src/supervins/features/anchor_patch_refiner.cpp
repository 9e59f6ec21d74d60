#include "supervins/features/anchor_patch_refiner.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

namespace supervins::features {

namespace {

// Below this standard deviation [grey levels] a patch is too flat to align: noise would steer it.
constexpr double kMinPatchStd = 1.0;

}  // namespace

AnchorPatchRefiner::AnchorPatchRefiner(const AnchorRefinerOptions& options) : options_(options) {
  if (options_.window < 5 || options_.window % 2 == 0)
    throw std::invalid_argument("AnchorPatchRefiner: the window must be odd and at least 5 px");
  if (!(options_.max_shift_px > 0.0)) throw std::invalid_argument("AnchorPatchRefiner: max_shift_px must be > 0");
  if (!(options_.min_correlation >= -1.0 && options_.min_correlation <= 1.0))
    throw std::invalid_argument("AnchorPatchRefiner: min_correlation must be within [-1, 1]");
  if (options_.max_iterations < 1 || !(options_.epsilon_px > 0.0))
    throw std::invalid_argument("AnchorPatchRefiner: the stopping criteria must be positive");
  samples_.resize(static_cast<std::size_t>(options_.window) * options_.window);
}

void AnchorPatchRefiner::makeAnchor(const cv::Mat& image, cv::Point2f p, AnchorPatch& anchor) {
  const int w = options_.window;
  const int h = w / 2;
  const std::size_t n = static_cast<std::size_t>(w) * w;
  cv::getRectSubPix(image, cv::Size(w + 2, w + 2), p, scratch_, CV_32F);
  anchor.values.resize(n);
  anchor.gx.resize(n);
  anchor.gy.resize(n);
  anchor.usable = false;
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int r = 0; r < w; ++r) {
    const float* row = scratch_.ptr<float>(r + 1) + 1;
    for (int c = 0; c < w; ++c) {
      sum += row[c];
      sum_sq += static_cast<double>(row[c]) * row[c];
    }
  }
  const double mean = sum / static_cast<double>(n);
  const double var = sum_sq / static_cast<double>(n) - mean * mean;
  if (!(var > kMinPatchStd * kMinPatchStd)) return;
  const double inv_std = 1.0 / std::sqrt(var);
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> sd;
  for (int r = 0; r < w; ++r) {
    const float* above = scratch_.ptr<float>(r);
    const float* row = scratch_.ptr<float>(r + 1);
    const float* below = scratch_.ptr<float>(r + 2);
    const double y = r - h;
    for (int c = 0; c < w; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * w + c;
      const double gx = 0.5 * (row[c + 2] - row[c]) * inv_std;
      const double gy = 0.5 * (below[c + 1] - above[c + 1]) * inv_std;
      anchor.values[k] = static_cast<float>((row[c + 1] - mean) * inv_std);
      anchor.gx[k] = static_cast<float>(gx);
      anchor.gy[k] = static_cast<float>(gy);
      const double x = c - h;
      sd << gx * x, gx * y, gx, gy * x, gy * y, gy;
      H.selfadjointView<Eigen::Lower>().rankUpdate(sd);
    }
  }
  H = H.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || ldlt.vectorD().minCoeff() <= 1e-9 * H.trace()) return;
  anchor.hessian_inverse = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
  anchor.usable = true;
}

AnchorOutcome AnchorPatchRefiner::refine(const AnchorPatch& anchor, const cv::Mat& image, cv::Point2f& p,
                                         double* correlation) {
  if (correlation) *correlation = -1.0;
  if (!anchor.usable) return AnchorOutcome::kReanchor;
  const int w = options_.window;
  const int h = w / 2;
  const std::size_t n = static_cast<std::size_t>(w) * w;
  const double max_u = image.cols - 1.001;
  const double max_v = image.rows - 1.001;
  // The warp from anchor-patch offsets (x, y) to image pixels: A * (x, y) + c.
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  Eigen::Vector2d c(p.x, p.y);
  double zncc = -1.0;
  for (int it = 0; it < options_.max_iterations; ++it) {
    // Sample the image under the warp.
    double sum = 0.0;
    double sum_sq = 0.0;
    for (int r = 0; r < w; ++r) {
      const double y = r - h;
      double u = A(0, 0) * -h + A(0, 1) * y + c.x();
      double v = A(1, 0) * -h + A(1, 1) * y + c.y();
      for (int col = 0; col < w; ++col, u += A(0, 0), v += A(1, 0)) {
        if (!(u >= 0.0 && v >= 0.0 && u < max_u && v < max_v)) return AnchorOutcome::kReanchor;
        const int iu = static_cast<int>(u);
        const int iv = static_cast<int>(v);
        const double au = u - iu;
        const double av = v - iv;
        const std::uint8_t* top = image.ptr<std::uint8_t>(iv) + iu;
        const std::uint8_t* bottom = top + image.step[0];
        const double value = (1.0 - av) * ((1.0 - au) * top[0] + au * top[1]) +
                             av * ((1.0 - au) * bottom[0] + au * bottom[1]);
        samples_[static_cast<std::size_t>(r) * w + col] = static_cast<float>(value);
        sum += value;
        sum_sq += value * value;
      }
    }
    const double mean = sum / static_cast<double>(n);
    const double var = sum_sq / static_cast<double>(n) - mean * mean;
    if (!(var > kMinPatchStd * kMinPatchStd)) return AnchorOutcome::kReanchor;
    const double inv_std = 1.0 / std::sqrt(var);
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    double dot = 0.0;
    for (int r = 0; r < w; ++r) {
      const double y = r - h;
      for (int col = 0; col < w; ++col) {
        const std::size_t k = static_cast<std::size_t>(r) * w + col;
        const double current = (samples_[k] - mean) * inv_std;
        const double e = current - anchor.values[k];
        dot += current * anchor.values[k];
        const double x = col - h;
        const double ex = anchor.gx[k] * e;
        const double ey = anchor.gy[k] * e;
        b[0] += ex * x;
        b[1] += ex * y;
        b[2] += ex;
        b[3] += ey * x;
        b[4] += ey * y;
        b[5] += ey;
      }
    }
    zncc = dot / static_cast<double>(n);
    const Eigen::Matrix<double, 6, 1> dp = anchor.hessian_inverse * b;
    // Inverse compositional update: W <- W o W(dp)^-1, W(dp)(x) = (I + D) x + d.
    Eigen::Matrix2d I_plus_D;
    I_plus_D << 1.0 + dp[0], dp[1], dp[3], 1.0 + dp[4];
    const double det = I_plus_D.determinant();
    if (!(std::abs(det) > 1e-6)) return AnchorOutcome::kReanchor;
    A = A * I_plus_D.inverse();
    const Eigen::Vector2d step = A * Eigen::Vector2d(dp[2], dp[5]);
    c -= step;
    const double det_A = A.determinant();
    if (!std::isfinite(det_A) || det_A < 0.5 || det_A > 2.0) return AnchorOutcome::kReanchor;
    if (step.norm() < options_.epsilon_px) break;
  }
  if (correlation) *correlation = zncc;
  if (zncc < options_.min_correlation) return AnchorOutcome::kDrop;
  const Eigen::Vector2d moved = c - Eigen::Vector2d(p.x, p.y);
  if (!moved.allFinite() || moved.norm() > options_.max_shift_px) return AnchorOutcome::kReanchor;
  p = cv::Point2f(static_cast<float>(c.x()), static_cast<float>(c.y()));
  return AnchorOutcome::kRefined;
}

}  // namespace supervins::features

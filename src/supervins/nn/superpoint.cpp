#include "supervins/nn/superpoint.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"
#include "supervins/nn/compute_threads.h"
#include "supervins/nn/dense_ops.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/weight_loading.h"

namespace supervins::nn {

namespace {
constexpr const char* kLayerNames[12] = {"conv1a", "conv1b", "conv2a", "conv2b", "conv3a", "conv3b",
                                         "conv4a", "conv4b", "convPa", "convPb", "convDa", "convDb"};

// cv::cornerSubPix's stopping rule; training/supervins_models/superpoint.py uses the same.
const cv::TermCriteria kCornerCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-3);

// A peak the fallback threshold adds must stand on image structure: its 9x9 neighbourhood in the
// input must span at least this many grey levels (of 255). On a constant image (a black,
// saturated or blank frame) the network's peaks still reach ~0.002, above the fallback
// threshold, and nothing there is a point; a plain wall's albedo and sensor noise pass (as
// Shi-Tomasi finds corners there too).
constexpr double kFallbackMinRangeDn = 2.0;
constexpr int kFallbackWindowRadius = 4;

// max - min of `gray` (8-bit, or float in [0, 1] scaled to 255) in the window around (x, y).
double greyRange(const cv::Mat& gray, int x, int y, int radius) {
  const int x0 = std::max(x - radius, 0), x1 = std::min(x + radius, gray.cols - 1);
  const int y0 = std::max(y - radius, 0), y1 = std::min(y + radius, gray.rows - 1);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(gray(cv::Range(y0, y1 + 1), cv::Range(x0, x1 + 1)), &lo, &hi);
  return gray.depth() == CV_8U ? hi - lo : 255.0 * (hi - lo);
}

}  // namespace

Eigen::Vector2d quadraticPeakOffset(const float* scores, int h, int w, int x, int y, int r) {
  double m = 0;
  for (int k = -r; k <= r; ++k) m += static_cast<double>(k) * k;
  m /= 2 * r + 1;
  double sx2 = 0, sx2y2 = 0, sq = 0;
  double b = 0, c = 0, d = 0, e = 0, g = 0;
  for (int dy = -r; dy <= r; ++dy) {
    const int yy = std::clamp(y + dy, 0, h - 1);
    for (int dx = -r; dx <= r; ++dx) {
      const int xx = std::clamp(x + dx, 0, w - 1);
      const double f = scores[static_cast<std::ptrdiff_t>(yy) * w + xx];
      const double X = dx, Y = dy, qx = X * X - m, qy = Y * Y - m;
      sx2 += X * X;
      sx2y2 += X * X * Y * Y;
      sq += qx * qx;
      b += X * f;
      c += Y * f;
      e += X * Y * f;
      d += qx * f;
      g += qy * f;
    }
  }
  b /= sx2;
  c /= sx2;  // sum(y^2) = sum(x^2) on a square grid
  e /= sx2y2;
  d /= sq;
  g /= sq;
  const double det = 4 * d * g - e * e;
  if (!(d < 0 && det > 0)) return Eigen::Vector2d::Zero();
  const double ox = -(2 * g * b - e * c) / det, oy = -(2 * d * c - e * b) / det;
  return {std::clamp(ox, -static_cast<double>(r), static_cast<double>(r)),
          std::clamp(oy, -static_cast<double>(r), static_cast<double>(r))};
}

SubpixelRefinement parseSubpixelRefinement(const std::string& text) {
  if (text == "none") return SubpixelRefinement::kNone;
  if (text == "quadratic") return SubpixelRefinement::kQuadratic;
  if (text == "corner") return SubpixelRefinement::kCorner;
  throw std::invalid_argument("sub-pixel refinement must be none, quadratic or corner, found '" + text + "'");
}

const char* subpixelRefinementName(SubpixelRefinement method) {
  switch (method) {
    case SubpixelRefinement::kQuadratic:
      return "quadratic";
    case SubpixelRefinement::kCorner:
      return "corner";
    case SubpixelRefinement::kNone:
      break;
  }
  return "none";
}

SuperPointConfig SuperPointConfig::fromWeights(const std::filesystem::path& weights) {
  const auto file = SafetensorsFile::open(weights);
  SuperPointConfig config;
  const char* stage[5] = {"conv1a", "conv2a", "conv3a", "conv4a", "convPa"};
  for (int i = 0; i < 5; ++i) {
    const auto& e = file.entry(std::string(stage[i]) + ".weight");
    if (e.shape.size() != 4)
      throw InputError(weights.string(), 0, fmt::format("tensor '{}.weight' is not a 4-d conv weight", stage[i]));
    config.widths[static_cast<std::size_t>(i)] = static_cast<int>(e.shape[0]);
  }
  const auto& db = file.entry("convDb.weight");
  if (db.shape.size() != 4) throw InputError(weights.string(), 0, "tensor 'convDb.weight' is not a 4-d conv weight");
  config.descriptor_dim = static_cast<int>(db.shape[0]);
  // The detector settings the weights were trained and evaluated with, where the file says.
  const auto& meta = file.metadata();
  try {
    if (const auto it = meta.find("keypoint_threshold"); it != meta.end())
      config.keypoint_threshold = std::stof(it->second);
    if (const auto it = meta.find("nms_radius"); it != meta.end()) config.nms_radius = std::stoi(it->second);
  } catch (const std::exception&) {
    throw InputError(weights.string(), 0, "metadata keypoint_threshold / nms_radius is not a number");
  }
  return config;
}

SuperPoint::SuperPoint(const std::filesystem::path& weights, const SuperPointConfig& config)
    : config_(config), graph_(config.precision) {
  const auto file = SafetensorsFile::open(weights);
  const auto [c1, c2, c3, c4, c5] = config.widths;
  const int in[12] = {1, c1, c1, c2, c2, c3, c3, c4, c4, c5, c4, c5};
  const int out[12] = {c1, c1, c2, c2, c3, c3, c4, c4, c5, 65, c5, config.descriptor_dim};
  for (int i = 0; i < 12; ++i) {
    const int kernel = (i == 9 || i == 11) ? 1 : 3;
    layers_[static_cast<std::size_t>(i)] = loadConv(file, kLayerNames[i], out[i], in[i], kernel);
  }
  if (config.nms_radius < 0) throw std::invalid_argument("SuperPoint: nms_radius must be >= 0");
  if (config.min_keypoints < 0) throw std::invalid_argument("SuperPoint: min_keypoints must be >= 0");
  if (config.subpixel != SubpixelRefinement::kNone &&
      (config.subpixel_window < 3 || config.subpixel_window > 15 || config.subpixel_window % 2 == 0))
    throw std::invalid_argument(
        fmt::format("SuperPoint: subpixel_window must be odd and in [3, 15], found {}", config.subpixel_window));
}

std::size_t SuperPoint::bufferAllocations() const {
  return graph_builds_ + dense_scores_.allocations() + padded_scores_.allocations() + nms_.allocations() +
         nms_work_.allocations() + sampled_.allocations();
}

void SuperPoint::prepare(int height, int width) {
  const int hp = (height + 7) / 8 * 8, wp = (width + 7) / 8 * 8;
  if (graph_.built() && hp == graph_height_ && wp == graph_width_) return;
  graph_.reset();
  const auto L = [&](int i) -> const ConvWeights& { return layers_[static_cast<std::size_t>(i)]; };
  input_ = graph_.input(1, hp, wp);
  auto x = graph_.conv(input_, L(0), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(1), 1, 1, Activation::kRelu);
  x = graph_.maxPool(x, 2, 2);
  x = graph_.conv(x, L(2), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(3), 1, 1, Activation::kRelu);
  x = graph_.maxPool(x, 2, 2);
  x = graph_.conv(x, L(4), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(5), 1, 1, Activation::kRelu);
  x = graph_.maxPool(x, 2, 2);
  x = graph_.conv(x, L(6), 1, 1, Activation::kRelu);
  x = graph_.conv(x, L(7), 1, 1, Activation::kRelu);
  logits_out_ = graph_.conv(graph_.conv(x, L(8), 1, 1, Activation::kRelu), L(9), 1, 0, Activation::kNone);
  // The descriptor head (5 % of the FLOPs) stays fp32 on the bf16 path: 256-d unit vectors
  // compared by dot products are where 8-bit mantissas show (max relative error 1.8e-2 in bf16,
  // against 1e-2 allowed; tests/nn/test_superpoint_parity.cpp).
  desc_out_ = graph_.conv(graph_.conv(x, L(10), 1, 1, Activation::kRelu, true), L(11), 1, 0, Activation::kNone, true);
  graph_.output(logits_out_);
  graph_.output(desc_out_);
  graph_.build();
  ++graph_builds_;
  graph_height_ = hp;
  graph_width_ = wp;
  padded_scores_.resize({hp, wp});
  nms_.resize({hp, wp});
  nms_work_.resize({5, hp, wp});
  sampled_.resize({config_.descriptor_dim});
}

Features SuperPoint::detectAndDescribe(const cv::Mat& gray) {
  Features out;
  detectAndDescribe(gray, out);
  return out;
}

void SuperPoint::detectAndDescribe(const cv::Mat& gray, Features& out) {
  if (gray.empty() || gray.channels() != 1 || (gray.depth() != CV_8U && gray.depth() != CV_32F))
    throw InputError("SuperPoint: expected a non-empty 8-bit or float single-channel image");
  const ComputeThreads threads(config_.threads);
  const int h = gray.rows, w = gray.cols;
  prepare(h, w);
  const int hp = graph_height_, wp = graph_width_;

  // Input in [0, 1], padded to a multiple of 8 by edge replication.
  float* in = graph_.inputData(input_);
  for (int y = 0; y < hp; ++y) {
    const int sy = std::min(y, h - 1);
    float* dst = in + static_cast<std::ptrdiff_t>(y) * wp;
    if (gray.depth() == CV_8U) {
      const auto* src = gray.ptr<unsigned char>(sy);
      for (int x = 0; x < w; ++x) dst[x] = static_cast<float>(src[x]) / 255.f;
    } else {
      const auto* src = gray.ptr<float>(sy);
      std::copy(src, src + w, dst);
    }
    std::fill(dst + w, dst + wp, dst[w - 1]);
  }
  if (config_.subpixel == SubpixelRefinement::kCorner) {
    input_image_.create(h, w, CV_32FC1);  // reallocates only when the size changes
    for (int y = 0; y < h; ++y) std::copy_n(in + static_cast<std::ptrdiff_t>(y) * wp, w, input_image_.ptr<float>(y));
  }
  const auto t0 = std::chrono::steady_clock::now();
  graph_.run();
  const auto t1 = std::chrono::steady_clock::now();
  network_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();

  // Dense detector probabilities and their suppression.
  const int hc = hp / 8, wc = wp / 8;
  detectorScores(graph_.outputData(logits_out_), hc, wc, padded_scores_.data());
  simpleNms(padded_scores_.data(), nms_.data(), nms_work_.data(), hp, wp, config_.nms_radius);
  dense_scores_.resize({h, w});
  for (int y = 0; y < h; ++y)
    std::copy_n(padded_scores_.data() + static_cast<std::ptrdiff_t>(y) * wp, w,
                dense_scores_.data() + static_cast<std::ptrdiff_t>(y) * w);

  // Candidates inside the image, away from the border, above threshold; best first (ties: raster).
  const int b = config_.remove_borders;
  const float* s = nms_.data();
  const auto collect = [&](float above, float at_most) {
    const std::size_t first = candidates_.size();
    for (int y = b; y < h - b; ++y) {
      const float* row = s + static_cast<std::ptrdiff_t>(y) * wp;
      for (int x = b; x < w - b; ++x)
        if (row[x] > above && row[x] <= at_most) candidates_.push_back(static_cast<std::int64_t>(y) * wp + x);
    }
    std::stable_sort(candidates_.begin() + static_cast<std::ptrdiff_t>(first), candidates_.end(),
                     [s](std::int64_t a, std::int64_t c) { return s[a] > s[c]; });
  };
  candidates_.clear();
  collect(config_.keypoint_threshold, std::numeric_limits<float>::infinity());
  above_threshold_ = candidates_.size();
  // All candidates stay (moreKeypoints() hands on the next strongest); the first n are returned:
  // those above the threshold, made up to min_keypoints when they are fewer by the fallback's
  // peaks (a second pass only then), strongest first, where the image has structure.
  const std::size_t cap =
      config_.max_keypoints >= 0 ? static_cast<std::size_t>(config_.max_keypoints) : candidates_.size();
  std::size_t n = std::min(above_threshold_, cap);
  const std::size_t wanted = std::min(static_cast<std::size_t>(config_.min_keypoints), cap);
  if (n < wanted) {
    collect(config_.keypoint_threshold_min, config_.keypoint_threshold);
    std::size_t kept = above_threshold_;
    for (std::size_t i = above_threshold_; i < candidates_.size() && kept < wanted; ++i) {
      const int y = static_cast<int>(candidates_[i] / wp), x = static_cast<int>(candidates_[i] % wp);
      if (greyRange(gray, x, y, kFallbackWindowRadius) >= kFallbackMinRangeDn) candidates_[kept++] = candidates_[i];
    }
    candidates_.resize(kept);
    n = kept;
  }
  returned_ = n;

  // Descriptors: normalise the map, sample bilinearly at the keypoints, normalise again.
  const int dim = config_.descriptor_dim;
  auto* desc_map = const_cast<float*>(graph_.outputData(desc_out_));
  l2NormalizeRows(desc_map, static_cast<std::int64_t>(hc) * wc, dim);
  out.descriptor_dim = dim;
  out.image_width = w;
  out.image_height = h;
  out.keypoints.resize(n);
  out.scores.resize(n);
  out.descriptors.resize(n * static_cast<std::size_t>(dim));
  constexpr float kCell = 8.f;
  const float sx = static_cast<float>(wc) * kCell - kCell / 2 - 0.5f;
  const float sy = static_cast<float>(hc) * kCell - kCell / 2 - 0.5f;
  for (std::size_t i = 0; i < n; ++i) {
    const int y = static_cast<int>(candidates_[i] / wp), x = static_cast<int>(candidates_[i] % wp);
    out.keypoints[i] = Eigen::Vector2f(static_cast<float>(x), static_cast<float>(y));
    out.scores[i] = s[candidates_[i]];
  }
  refineSubpixel(out);
  for (std::size_t i = 0; i < n; ++i) {
    const float gx = ((out.keypoints[i].x() - kCell / 2 + 0.5f) / sx) * 2.f - 1.f;
    const float gy = ((out.keypoints[i].y() - kCell / 2 + 0.5f) / sy) * 2.f - 1.f;
    float* d = out.descriptors.data() + i * static_cast<std::size_t>(dim);
    gridSampleBilinear(desc_map, hc, wc, dim, gx, gy, true, d);
  }
  l2NormalizeRows(out.descriptors.data(), static_cast<std::int64_t>(n), dim);
  postprocess_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
}

void SuperPoint::moreKeypoints(const Features& last, std::size_t max_keypoints, Features& out) const {
  const std::size_t n = std::min(last.size(), returned_);
  const std::size_t total = std::max(n, std::min(max_keypoints, above_threshold_));
  const int dim = config_.descriptor_dim;
  const auto d = static_cast<std::size_t>(dim);
  out.descriptor_dim = dim;
  out.image_width = last.image_width;
  out.image_height = last.image_height;
  out.keypoints.assign(last.keypoints.begin(), last.keypoints.begin() + static_cast<std::ptrdiff_t>(n));
  out.scores.assign(last.scores.begin(), last.scores.begin() + static_cast<std::ptrdiff_t>(n));
  out.descriptors.assign(last.descriptors.begin(), last.descriptors.begin() + static_cast<std::ptrdiff_t>(n * d));
  if (total == n) return;
  const int wp = graph_width_;
  out.keypoints.resize(total);
  out.scores.resize(total);
  out.descriptors.resize(total * d);
  for (std::size_t i = n; i < total; ++i) {
    const int y = static_cast<int>(candidates_[i] / wp), x = static_cast<int>(candidates_[i] % wp);
    out.keypoints[i] = Eigen::Vector2f(static_cast<float>(x), static_cast<float>(y));
    out.scores[i] = nms_.data()[candidates_[i]];
  }
  // The map is the one detectAndDescribe normalised; the peaks are inside the image, so the
  // sampler's clamp does nothing.
  sampleDenseDescriptors(graph_.outputData(desc_out_), graph_.height(desc_out_), graph_.width(desc_out_), dim,
                         last.image_width, last.image_height, out.keypoints.data() + n, total - n,
                         out.descriptors.data() + n * d);
}

void SuperPoint::refineSubpixel(Features& out) {
  const int r = config_.subpixel_window / 2;
  switch (config_.subpixel) {
    case SubpixelRefinement::kNone:
      return;
    case SubpixelRefinement::kQuadratic:
      for (auto& k : out.keypoints) {
        const int x = static_cast<int>(k.x()), y = static_cast<int>(k.y());
        const Eigen::Vector2d o = quadraticPeakOffset(dense_scores_.data(), out.image_height, out.image_width, x, y, r);
        k = Eigen::Vector2f(static_cast<float>(x + o.x()), static_cast<float>(y + o.y()));
      }
      return;
    case SubpixelRefinement::kCorner:
      if (out.keypoints.empty()) return;
      corner_work_.resize(out.keypoints.size());
      for (std::size_t i = 0; i < out.keypoints.size(); ++i)
        corner_work_[i] = cv::Point2f(out.keypoints[i].x(), out.keypoints[i].y());
      cv::cornerSubPix(input_image_, corner_work_, cv::Size(r, r), cv::Size(-1, -1), kCornerCriteria);
      for (std::size_t i = 0; i < out.keypoints.size(); ++i)
        out.keypoints[i] = Eigen::Vector2f(corner_work_[i].x, corner_work_[i].y);
      return;
  }
}

std::string descriptorSpaceName(const SuperPointConfig& config) {
  if (config.widths == std::array<int, 5>{64, 64, 128, 128, 256}) return "superpoint";
  return fmt::format("superpoint-{}-{}-{}-{}-{}", config.widths[0], config.widths[1], config.widths[2],
                     config.widths[3], config.widths[4]);
}

void sampleDenseDescriptors(const float* dense, int cells_high, int cells_wide, int dim, int image_width,
                            int image_height, const Eigen::Vector2f* pixels, std::size_t n, float* out) {
  if (n == 0) return;
  if (dense == nullptr || cells_high <= 0 || cells_wide <= 0 || image_width <= 0 || image_height <= 0)
    throw std::invalid_argument("sampleDenseDescriptors: no descriptor map");
  constexpr float kCell = 8.f;
  const float sx = static_cast<float>(cells_wide) * kCell - kCell / 2 - 0.5f;
  const float sy = static_cast<float>(cells_high) * kCell - kCell / 2 - 0.5f;
  for (std::size_t i = 0; i < n; ++i) {
    const float x = std::clamp(pixels[i].x(), 0.f, static_cast<float>(image_width - 1));
    const float y = std::clamp(pixels[i].y(), 0.f, static_cast<float>(image_height - 1));
    const float gx = ((x - kCell / 2 + 0.5f) / sx) * 2.f - 1.f;
    const float gy = ((y - kCell / 2 + 0.5f) / sy) * 2.f - 1.f;
    gridSampleBilinear(dense, cells_high, cells_wide, dim, gx, gy, true, out + i * static_cast<std::size_t>(dim));
  }
  l2NormalizeRows(out, static_cast<std::int64_t>(n), dim);
}

}  // namespace supervins::nn

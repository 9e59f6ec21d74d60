// `supervins features --image A --image B --extractor superpoint|xfeat --weights W
// [--matcher-weights M] --out vis.png`: runs a learned extractor on two images, matches them with
// LightGlue when matcher weights are given, and draws keypoints and matches side by side. The
// quickest way to look at what the networks do on your own images.

#include <chrono>
#include <memory>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands/commands.h"
#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "supervins/nn/lightglue.h"
#include "supervins/nn/superpoint.h"
#include "supervins/nn/xfeat.h"

namespace supervins::app {

namespace {

struct FeaturesOptions {
  std::vector<std::string> images;
  std::string extractor = "superpoint";
  std::string weights;
  std::string matcher_weights;
  std::string out;
  std::string precision = "fp32";
  int max_keypoints = 1024;
  float match_threshold = 0.1f;
};

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

cv::Scalar scoreColour(float score) {
  // red (0) -> yellow -> green (1), BGR
  const float s = std::clamp(score, 0.f, 1.f);
  return s < 0.5f ? cv::Scalar(0, 510 * s, 255) : cv::Scalar(0, 255, 510 * (1.f - s));
}

void run(const FeaturesOptions& o) {
  if (o.images.size() != 2) throw InputError("features: give exactly two --image");
  cv::Mat gray[2];
  for (int i = 0; i < 2; ++i) {
    gray[i] = cv::imread(o.images[static_cast<std::size_t>(i)], cv::IMREAD_GRAYSCALE);
    if (gray[i].empty()) throw InputError(o.images[static_cast<std::size_t>(i)], 0, "cannot read the image");
  }
  const nn::Precision precision = nn::parsePrecision(o.precision);
  nn::Features f[2];
  const auto t0 = std::chrono::steady_clock::now();
  double extract_ms = 0;
  if (o.extractor == "superpoint") {
    auto config = nn::SuperPointConfig::fromWeights(o.weights);
    config.max_keypoints = o.max_keypoints;
    config.precision = precision;
    nn::SuperPoint net(o.weights, config);
    for (int i = 0; i < 2; ++i) net.detectAndDescribe(gray[i], f[i]);
    extract_ms = msSince(t0);
  } else if (o.extractor == "xfeat") {
    nn::XFeatConfig config;
    config.max_keypoints = o.max_keypoints;
    config.precision = precision;
    nn::XFeat net(o.weights, config);
    for (int i = 0; i < 2; ++i) net.detectAndDescribe(gray[i], f[i]);
    extract_ms = msSince(t0);
  } else {
    throw InputError(fmt::format("features: unknown extractor '{}' (superpoint or xfeat)", o.extractor));
  }
  nn::MatchResult matches;
  double match_ms = 0;
  if (!o.matcher_weights.empty()) {
    auto config = nn::LightGlueConfig::fromWeights(o.matcher_weights);
    config.filter_threshold = o.match_threshold;
    nn::LightGlue glue(o.matcher_weights, config);
    const auto t1 = std::chrono::steady_clock::now();
    glue.match(f[0], f[1], matches);
    match_ms = msSince(t1);
  }
  fmt::print("{}: {} and {} keypoints ({:.0f} ms for both, first call included)\n", o.extractor, f[0].size(),
             f[1].size(), extract_ms);
  if (!o.matcher_weights.empty())
    fmt::print("lightglue: {} matches above {:.2f}, {} layers ({:.0f} ms)\n", matches.matches.size(), o.match_threshold,
               matches.stop_layer, match_ms);

  // Side by side in colour; keypoints in blue, matches as lines coloured by score.
  cv::Mat colour[2];
  for (int i = 0; i < 2; ++i) cv::cvtColor(gray[i], colour[i], cv::COLOR_GRAY2BGR);
  const int height = std::max(gray[0].rows, gray[1].rows);
  cv::Mat canvas(height, gray[0].cols + gray[1].cols, CV_8UC3, cv::Scalar(0, 0, 0));
  colour[0].copyTo(canvas(cv::Rect(0, 0, gray[0].cols, gray[0].rows)));
  colour[1].copyTo(canvas(cv::Rect(gray[0].cols, 0, gray[1].cols, gray[1].rows)));
  const cv::Point2f offset(static_cast<float>(gray[0].cols), 0.f);
  for (int i = 0; i < 2; ++i)
    for (const auto& k : f[i].keypoints)
      cv::circle(canvas, cv::Point2f(k.x(), k.y()) + (i == 1 ? offset : cv::Point2f()), 2, cv::Scalar(255, 128, 0), 1,
                 cv::LINE_AA);
  for (const auto& m : matches.matches) {
    const auto& a = f[0].keypoints[static_cast<std::size_t>(m.index0)];
    const auto& b = f[1].keypoints[static_cast<std::size_t>(m.index1)];
    cv::line(canvas, cv::Point2f(a.x(), a.y()), cv::Point2f(b.x(), b.y()) + offset, scoreColour(m.score), 1,
             cv::LINE_AA);
  }
  cv::rectangle(canvas, cv::Rect(0, 0, std::min(canvas.cols, 560), 32), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(canvas,
              fmt::format("{} + {}: {} / {} keypoints, {} matches", o.extractor,
                          o.matcher_weights.empty() ? "no matcher" : "LightGlue", f[0].size(), f[1].size(),
                          matches.matches.size()),
              cv::Point(10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", canvas, png)) throw InputError(o.out, 0, "cannot encode the picture");
  writeFileAtomically(o.out, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
  fmt::print("wrote {}\n", o.out);
}

}  // namespace

void registerFeaturesCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("features", "Detect, describe and match two images with the learned networks; draw it");
  auto o = std::make_shared<FeaturesOptions>();
  cmd->add_option("--image", o->images, "An image (give two)")->required()->expected(2);
  cmd->add_option("--extractor", o->extractor, "superpoint or xfeat")
      ->check(CLI::IsMember({"superpoint", "xfeat"}))
      ->capture_default_str();
  cmd->add_option("--weights", o->weights, "Extractor weights (.safetensors)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--matcher-weights", o->matcher_weights,
                  "LightGlue weights (.safetensors); omit to draw keypoints only")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output picture (.png)")->required();
  cmd->add_option("--max-keypoints", o->max_keypoints, "Keypoints per image")->capture_default_str();
  cmd->add_option("--match-threshold", o->match_threshold, "Minimum match probability")->capture_default_str();
  cmd->add_option("--precision", o->precision, "fp32 or bf16 convolutions")
      ->check(CLI::IsMember({"fp32", "bf16"}))
      ->capture_default_str();
  cmd->callback([o] { run(*o); });
}

}  // namespace supervins::app

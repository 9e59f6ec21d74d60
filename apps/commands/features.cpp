// `supervins features`: the learned front end's extractor and matcher on image pairs, with the
// settings `supervins run` uses, as a tool to look at and to measure with.
//
//   supervins features --image A --image B [--out vis.png] [--json F] [--klt]
//   supervins features --pairs LIST --json F [--klt]
//
// Settings: the front-end keys of a run config (--config, default the shipped
// config/euroc_mono_imu_superpoint.yaml): the weights it names (the shipped ones), the image size
// the networks see (learned_long_side), top-k, detector threshold, NMS radius, sub-pixel
// refinement and precision of the extractor, the LightGlue filter (matche_score_threshold) and
// adaptive depth/width, and for --klt the KLT tracker's detector and tracking keys (max_cnt,
// min_dist, shi_tomasi_quality, klt_window, klt_levels, flow_back, flow_back_max_error). The
// options below override single settings. The networks are loaded once for all pairs.
//
// JSON (one file for all pairs): {"settings": {...}, "pairs": [{"image0", "image1", "width0",
// "height0", "width1", "height1", "network_size0": [w, h], "network_size1", "keypoints0":
// [[x, y, score], ...], "keypoints1", "matches": [[i0, i1, probability], ...], "stop_layer",
// "klt": [[x0, y0, x1, y1], ...] (with --klt), "extract_ms", "match_ms"}, ...]}. Keypoints are in
// the pixels of the original images (pixel centres at integers), as the estimator receives them.
//
// LIST: one pair a line, two image paths separated by white space (relative to the list's
// folder); blank lines and lines starting with '#' are skipped.

#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands/commands.h"
#include "commands/option_checks.h"
#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"
#include "supervins/config/vins_config.h"
#include "supervins/features/image_pyramid.h"
#include "supervins/features/pyramidal_klt.h"
#include "supervins/features/shi_tomasi_detector.h"
#include "supervins/frontend/klt_options.h"
#include "supervins/frontend/learned_extractor.h"
#include "supervins/frontend/learned_feature_tracker.h"
#include "supervins/io/atomic_file.h"
#include "supervins/nn/lightglue.h"

namespace supervins::app {

namespace {

namespace fs = std::filesystem;

struct FeaturesOptions {
  std::vector<std::string> images;
  std::string pairs;
  std::string config = std::string(SUPERVINS_CONFIG_DIR) + "/euroc_mono_imu_superpoint.yaml";
  std::string extractor = "superpoint";
  std::string weights;
  std::string matcher_weights;
  bool no_matcher = false;
  std::string out;
  std::string json;
  bool klt = false;
  // Overrides of the config's settings; the sentinel (-1, empty) keeps the config's.
  int long_side = -1;
  int max_keypoints = -1;
  double match_threshold = -1;
  std::string precision;
  std::string subpixel;
  int subpixel_window = -1;
};

struct ImagePair {
  std::string image0, image1;
  std::string source;  ///< "LIST:line" for messages
};

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

cv::Scalar scoreColour(float score) {
  // red (0) -> yellow -> green (1), BGR
  const float s = std::clamp(score, 0.f, 1.f);
  return s < 0.5f ? cv::Scalar(0, 510 * s, 255) : cv::Scalar(0, 255, 510 * (1.f - s));
}

std::vector<ImagePair> readPairList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open the pair list");
  const fs::path dir = fs::path(path).parent_path();
  auto resolved = [&dir](const std::string& p) { return fs::path(p).is_absolute() ? p : (dir / p).string(); };
  std::vector<ImagePair> pairs;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string a, b, extra;
    if (!(fields >> a) || a.front() == '#') continue;
    if (!(fields >> b) || (fields >> extra))
      throw InputError(path, number, "expected two image paths separated by white space");
    pairs.push_back({resolved(a), resolved(b), fmt::format("{}:{}", path, number)});
  }
  if (pairs.empty()) throw InputError(path, 0, "the pair list has no pairs");
  return pairs;
}

cv::Mat readGray(const ImagePair& pair, const std::string& image) {
  cv::Mat gray = cv::imread(image, cv::IMREAD_GRAYSCALE);
  if (!gray.empty()) return gray;
  if (pair.source.empty()) throw InputError(image, 0, "cannot read the image");
  // InputError(file, line, ...) names the list's line; the image path is in the message.
  const auto colon = pair.source.rfind(':');
  throw InputError(pair.source.substr(0, colon), std::stoi(pair.source.substr(colon + 1)),
                   fmt::format("cannot read the image '{}'", image));
}

/// The run config's front-end settings with the command line's overrides applied.
FrontendConfig frontendSettings(const FeaturesOptions& o) {
  const YamlFile yaml(o.config);
  FrontendConfig f = readFrontendConfig(yaml);
  LearnedTrackerConfig& l = f.learned;
  if (o.long_side >= 0) l.long_side = o.long_side;
  if (o.max_keypoints >= 0) l.max_keypoints = o.max_keypoints;
  if (o.match_threshold >= 0) f.match_score_threshold = o.match_threshold;
  if (!o.precision.empty()) l.precision = o.precision;
  if (!o.subpixel.empty()) l.subpixel = o.subpixel;
  if (o.subpixel_window >= 0) l.subpixel_window = o.subpixel_window;
  if (!o.weights.empty()) (o.extractor == "xfeat" ? l.xfeat_weight_path : f.extractor_weight_path) = o.weights;
  if (!o.matcher_weights.empty())
    (o.extractor == "xfeat" ? l.lighterglue_weight_path : f.matcher_weight_path) = o.matcher_weights;
  f.validate("command line / " + o.config);
  l.validate("command line / " + o.config);
  return f;
}

std::string requireFile(const std::string& path, const char* key, const std::string& config) {
  if (path.empty()) throw ConfigError(config, key, "not set; give it in the config or on the command line");
  if (!fs::is_regular_file(path)) throw ConfigError(config, key, fmt::format("'{}' does not exist", path));
  return path;
}

void drawPicture(const cv::Mat (&gray)[2], const LearnedKeypoints (&k)[2], const nn::MatchResult& matches,
                 const std::vector<std::array<float, 4>>& klt, const std::string& title, const std::string& path) {
  cv::Mat colour[2];
  for (int i = 0; i < 2; ++i) cv::cvtColor(gray[i], colour[i], cv::COLOR_GRAY2BGR);
  const int height = std::max(gray[0].rows, gray[1].rows);
  cv::Mat canvas(height, gray[0].cols + gray[1].cols, CV_8UC3, cv::Scalar(0, 0, 0));
  colour[0].copyTo(canvas(cv::Rect(0, 0, gray[0].cols, gray[0].rows)));
  colour[1].copyTo(canvas(cv::Rect(gray[0].cols, 0, gray[1].cols, gray[1].rows)));
  const cv::Point2f offset(static_cast<float>(gray[0].cols), 0.f);
  auto pt = [](const Eigen::Vector2d& p) { return cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())); };
  for (int i = 0; i < 2; ++i)
    for (const auto& p : k[i].uv)
      cv::circle(canvas, pt(p) + (i == 1 ? offset : cv::Point2f()), 2, cv::Scalar(255, 128, 0), 1, cv::LINE_AA);
  for (const auto& c : klt)  // KLT in magenta, under the matches
    cv::line(canvas, cv::Point2f(c[0], c[1]), cv::Point2f(c[2], c[3]) + offset, cv::Scalar(255, 0, 255), 1,
             cv::LINE_AA);
  for (const auto& m : matches.matches)
    cv::line(canvas, pt(k[0].uv[static_cast<std::size_t>(m.index0)]),
             pt(k[1].uv[static_cast<std::size_t>(m.index1)]) + offset, scoreColour(m.score), 1, cv::LINE_AA);
  cv::rectangle(canvas, cv::Rect(0, 0, std::min(canvas.cols, 640), 32), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(canvas, title, cv::Point(10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", canvas, png)) throw InputError(path, 0, "cannot encode the picture");
  writeFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

// A float setting as the decimal it was written as (0.005f, not 0.004999999888...).
double decimal(float v) {
  return std::stod(fmt::format("{}", v));
}

nlohmann::json keypointsJson(const LearnedKeypoints& k) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < k.size(); ++i) out.push_back({k.uv[i].x(), k.uv[i].y(), k.net.scores[i]});
  return out;
}

void run(const FeaturesOptions& o) {
  if (o.pairs.empty() == o.images.empty()) throw CLI::ValidationError("features", "give two --image or --pairs LIST");
  if (!o.images.empty() && o.images.size() != 2) throw CLI::ValidationError("--image", "give exactly two --image");
  if (!o.pairs.empty() && !o.out.empty())
    throw CLI::ValidationError("--out", "--out draws one pair; with --pairs write --json");
  const std::vector<ImagePair> pairs =
      o.pairs.empty() ? std::vector<ImagePair>{{o.images[0], o.images[1], ""}} : readPairList(o.pairs);

  const FrontendConfig f = frontendSettings(o);
  const LearnedTrackerConfig& l = f.learned;
  const bool xfeat = o.extractor == "xfeat";
  const std::string weights =
      requireFile(xfeat ? l.xfeat_weight_path : f.extractor_weight_path,
                  xfeat ? "xfeat_weight_path (--weights)" : "extractor_weight_path (--weights)", o.config);
  std::string matcher_weights;
  if (!o.no_matcher)
    matcher_weights = requireFile(
        xfeat ? l.lighterglue_weight_path : f.matcher_weight_path,
        xfeat ? "lighterglue_weight_path (--matcher-weights)" : "matcher_weight_path (--matcher-weights)", o.config);

  // The networks, once for all pairs, exactly as the learned tracker builds them.
  const auto t_load = std::chrono::steady_clock::now();
  LearnedExtractorOptions extractor_options =
      learnedExtractorOptions(l, xfeat ? LearnedExtractorKind::kXFeat : LearnedExtractorKind::kSuperPoint, weights);
  if (!xfeat) {
    // The threshold and NMS radius a config leaves out are the ones the weights were evaluated with.
    const YamlFile yaml(o.config);
    const auto from_weights = nn::SuperPointConfig::fromWeights(weights);
    if (!yaml.has("superpoint_keypoint_threshold"))
      extractor_options.keypoint_threshold = from_weights.keypoint_threshold;
    if (!yaml.has("superpoint_nms_radius")) extractor_options.nms_radius = from_weights.nms_radius;
  }
  LearnedExtractor extractor(extractor_options);
  std::optional<nn::LightGlue> matcher;
  if (!matcher_weights.empty()) {
    matcher.emplace(matcher_weights, learnedMatcherConfig(f, matcher_weights));
    if (matcher->config().input_dim != extractor.descriptorDim())
      throw ConfigError(matcher_weights, "matcher_weight_path",
                        fmt::format("this matcher takes {}-d descriptors, the extractor {} gives {}-d",
                                    matcher->config().input_dim, weights, extractor.descriptorDim()));
  }
  const double load_ms = msSince(t_load);
  features::ShiTomasiDetector detector(features::ShiTomasiOptions{f.shi_tomasi_quality, 3});
  features::PyramidalKlt klt(frontend_detail::temporalKltOptions(f));

  nlohmann::json settings = {
      {"config", o.config},
      {"extractor", o.extractor},
      {"weights", weights},
      {"matcher_weights", matcher_weights},
      {"long_side", l.long_side},
      {"max_keypoints", extractor_options.max_keypoints},
      {"keypoint_threshold",
       xfeat ? nlohmann::json(nullptr) : nlohmann::json(decimal(extractor_options.keypoint_threshold))},
      {"nms_radius", xfeat ? nlohmann::json(nullptr) : nlohmann::json(extractor_options.nms_radius)},
      {"min_keypoints", xfeat ? nlohmann::json(nullptr) : nlohmann::json(extractor_options.min_keypoints)},
      {"keypoint_threshold_min",
       xfeat ? nlohmann::json(nullptr) : nlohmann::json(decimal(extractor_options.keypoint_threshold_min))},
      {"subpixel", xfeat ? "none" : nn::subpixelRefinementName(extractor_options.subpixel)},
      {"subpixel_window", extractor_options.subpixel_window},
      {"precision", l.precision},
      {"match_threshold",
       matcher ? nlohmann::json(decimal(matcher->config().filter_threshold)) : nlohmann::json(nullptr)},
      {"depth_confidence",
       matcher ? nlohmann::json(decimal(matcher->config().depth_confidence)) : nlohmann::json(nullptr)},
      {"width_confidence",
       matcher ? nlohmann::json(decimal(matcher->config().width_confidence)) : nlohmann::json(nullptr)}};
  if (o.klt)
    settings["klt"] = {{"max_cnt", f.max_cnt},
                       {"min_dist", f.min_dist},
                       {"shi_tomasi_quality", f.shi_tomasi_quality},
                       {"klt_window", f.klt_window},
                       {"klt_levels", f.klt_levels},
                       {"flow_back", f.flow_back},
                       {"flow_back_max_error", f.flow_back_max_error_px}};
  fmt::print(
      "{}: long side {}, top {}, {} (weights and matcher loaded in {:.0f} ms)\n", o.extractor,
      l.long_side == 0 ? std::string("full") : std::to_string(l.long_side), extractor_options.max_keypoints,
      xfeat ? std::string("official detector settings")
            : fmt::format("threshold {}{}, NMS radius {}, sub-pixel {}", extractor_options.keypoint_threshold,
                          extractor_options.min_keypoints > 0
                              ? fmt::format(" (down to {} for at least {})", extractor_options.keypoint_threshold_min,
                                            extractor_options.min_keypoints)
                              : std::string(),
                          extractor_options.nms_radius, nn::subpixelRefinementName(extractor_options.subpixel)),
      load_ms);

  nlohmann::json out_pairs = nlohmann::json::array();
  LearnedKeypoints k[2];
  nn::MatchResult matches;
  features::ImagePyramid pyramid[2];
  std::vector<cv::Point2f> corners, tracked;
  std::vector<std::uint8_t> status;
  std::vector<std::array<float, 4>> correspondences;
  for (const ImagePair& pair : pairs) {
    const cv::Mat gray[2] = {readGray(pair, pair.image0), readGray(pair, pair.image1)};
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 2; ++i) extractor.extract(gray[i], k[i]);
    const double extract_ms = msSince(t0);
    matches = nn::MatchResult{};
    const auto t1 = std::chrono::steady_clock::now();
    if (matcher) matcher->match(k[0].net, k[1].net, matches);
    const double match_ms = msSince(t1);
    correspondences.clear();
    if (o.klt) {
      // The KLT front end's detection and frame-to-frame tracking (without its fundamental-matrix
      // RANSAC, which needs the calibration): Shi-Tomasi corners in the first image, followed into
      // the second with the backward check.
      if (gray[0].size() != gray[1].size())
        throw InputError(pair.source.empty() ? pair.image1 : pair.source, 0, "--klt needs two images of the same size");
      corners.clear();
      detector.detect(gray[0], cv::Mat(), f.max_cnt, f.min_dist, corners);
      for (int i = 0; i < 2; ++i) pyramid[i].build(gray[i], f.klt_window, f.klt_levels);
      klt.track(pyramid[0], pyramid[1], corners, tracked, status);
      for (std::size_t i = 0; i < corners.size(); ++i)
        if (status[i]) correspondences.push_back({corners[i].x, corners[i].y, tracked[i].x, tracked[i].y});
    }
    fmt::print("{} | {}: {} and {} keypoints ({:.0f} ms), {} matches ({:.0f} ms){}\n", pair.image0, pair.image1,
               k[0].size(), k[1].size(), extract_ms, matches.matches.size(), match_ms,
               o.klt ? fmt::format(", KLT {} of {} corners", correspondences.size(), corners.size()) : "");
    if (!o.json.empty()) {
      nlohmann::json p = {{"image0", pair.image0},
                          {"image1", pair.image1},
                          {"width0", gray[0].cols},
                          {"height0", gray[0].rows},
                          {"width1", gray[1].cols},
                          {"height1", gray[1].rows},
                          {"network_size0", {k[0].net_size.x(), k[0].net_size.y()}},
                          {"network_size1", {k[1].net_size.x(), k[1].net_size.y()}},
                          {"keypoints0", keypointsJson(k[0])},
                          {"keypoints1", keypointsJson(k[1])},
                          {"matches", nlohmann::json::array()},
                          {"stop_layer", matches.stop_layer},
                          {"extract_ms", extract_ms},
                          {"match_ms", match_ms}};
      for (const auto& m : matches.matches) p["matches"].push_back({m.index0, m.index1, m.score});
      if (o.klt) {
        nlohmann::json& klt_json = p["klt"] = nlohmann::json::array();
        for (const auto& c : correspondences) klt_json.push_back({c[0], c[1], c[2], c[3]});
      }
      out_pairs.push_back(std::move(p));
    }
    if (!o.out.empty()) {
      drawPicture(gray, k, matches, correspondences,
                  fmt::format("{} + {}: {} / {} keypoints, {} matches{}", o.extractor,
                              matcher ? "LightGlue" : "no matcher", k[0].size(), k[1].size(), matches.matches.size(),
                              o.klt ? fmt::format(", KLT {}", correspondences.size()) : ""),
                  o.out);
      fmt::print("wrote {}\n", o.out);
    }
  }
  if (!o.json.empty()) {
    const nlohmann::json doc = {{"settings", settings}, {"pairs", out_pairs}};
    writeFileAtomically(o.json, [&](std::ostream& out) { out << doc.dump(1) << '\n'; });
    fmt::print("wrote {} ({} pairs)\n", o.json, out_pairs.size());
  }
}

}  // namespace

void registerFeaturesCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "features", "Detect, describe and match image pairs with the learned front end's networks and settings");
  auto o = std::make_shared<FeaturesOptions>();
  auto* image = cmd->add_option("--image", o->images, "An image (give two)")->expected(2);
  auto* pairs = cmd->add_option("--pairs", o->pairs,
                                "Text file, one pair a line: two image paths (relative to the file's folder)")
                    ->check(CLI::ExistingFile);
  image->excludes(pairs);
  cmd->add_option("--config", o->config, "Run config whose front-end keys give the settings")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--extractor", o->extractor, "superpoint or xfeat")
      ->check(CLI::IsMember({"superpoint", "xfeat"}))
      ->capture_default_str();
  cmd->add_option("--weights", o->weights, "Extractor weights (default: the config's)")->check(CLI::ExistingFile);
  cmd->add_option("--matcher-weights", o->matcher_weights, "LightGlue weights (default: the config's)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-matcher", o->no_matcher, "Keypoints only");
  cmd->add_option("--out", o->out, "Picture of the pair (.png): keypoints, matches, KLT")->check(writableOutputFile());
  cmd->add_option("--json", o->json, "Keypoints, matches (and KLT) of every pair and the settings, as JSON")
      ->check(writableOutputFile());
  cmd->add_flag("--klt", o->klt, "Also track the KLT front end's corners from the first image to the second");
  cmd->add_option("--long-side", o->long_side, "Override learned_long_side (0 = full resolution)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-keypoints", o->max_keypoints, "Override learned_max_keypoints")->check(CLI::PositiveNumber);
  cmd->add_option("--match-threshold", o->match_threshold, "Override matche_score_threshold")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--precision", o->precision, "Override nn_precision (fp32 or bf16)")
      ->check(CLI::IsMember({"fp32", "bf16"}));
  cmd->add_option("--subpixel", o->subpixel, "Override superpoint_subpixel (none, quadratic or corner)")
      ->check(CLI::IsMember({"none", "quadratic", "corner"}));
  cmd->add_option("--subpixel-window", o->subpixel_window, "Override superpoint_subpixel_window (odd, 3..15)")
      ->check(CLI::Range(3, 15));
  cmd->callback([o] { run(*o); });
}

}  // namespace supervins::app

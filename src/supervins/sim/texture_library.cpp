#include "supervins/sim/texture_library.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"
#include "supervins/sim/counter_rng.h"

namespace supervins::sim {

namespace fs = std::filesystem;

namespace {

bool isPowerOfTwo(int n) {
  return n > 0 && (n & (n - 1)) == 0;
}

/// Stretches the 1st..99th percentile of an 8-bit grey image to [lo, hi] as CV_32F.
cv::Mat toReflectance(const cv::Mat& grey8, float lo, float hi) {
  std::array<std::size_t, 256> histogram{};
  for (int y = 0; y < grey8.rows; ++y) {
    const auto* row = grey8.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey8.cols; ++x) ++histogram[row[x]];
  }
  const std::size_t total = grey8.total();
  auto percentile = [&](double q) {
    const auto target = static_cast<std::size_t>(q * static_cast<double>(total));
    std::size_t cumulative = 0;
    for (int v = 0; v < 256; ++v) {
      cumulative += histogram[static_cast<std::size_t>(v)];
      if (cumulative > target) return v;
    }
    return 255;
  };
  const double p_lo = percentile(0.01);
  const double p_hi = std::max<double>(percentile(0.99), p_lo + 1.0);
  cv::Mat out;
  grey8.convertTo(out, CV_32F, (hi - lo) / (p_hi - p_lo), lo - p_lo * (hi - lo) / (p_hi - p_lo));
  cv::min(out, 1.0, out);
  cv::max(out, 0.0, out);
  return out;
}

cv::Mat squareCrop(const cv::Mat& image) {
  const int side = std::min(image.cols, image.rows);
  return image(cv::Rect((image.cols - side) / 2, (image.rows - side) / 2, side, side));
}

/// The square crop (side 70 % or 100 % of the shorter side, on a 5 x 5 grid of positions) with
/// the largest share of textured 8 x 8 blocks at a preview scale (shorter side 256 px):
/// photographs often hold a plain sky or a blurred background, which would make textureless
/// walls.
cv::Mat mostTexturedSquare(const cv::Mat& image) {
  const int shorter = std::min(image.cols, image.rows);
  const double scale = 256.0 / shorter;
  cv::Mat preview;
  cv::resize(image, preview, cv::Size(), scale, scale, cv::INTER_AREA);
  preview.convertTo(preview, CV_32F);
  cv::Mat smooth;
  cv::GaussianBlur(preview, smooth, cv::Size(0, 0), 2.0);
  const cv::Mat detail = preview - smooth;
  constexpr int kBlock = 8;
  const int bw = preview.cols / kBlock, bh = preview.rows / kBlock;
  cv::Mat textured = cv::Mat::zeros(bh, bw, CV_32S);
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      cv::Scalar mean, stddev;
      cv::meanStdDev(detail(cv::Rect(bx * kBlock, by * kBlock, kBlock, kBlock)), mean, stddev);
      textured.at<int>(by, bx) = stddev[0] > 3.0 ? 1 : 0;  // grey levels of detail: visible texture
    }
  cv::Rect best(0, 0, shorter, shorter);
  double best_score = -1.0;
  for (const double fraction : {1.0, 0.7}) {
    const int side = static_cast<int>(fraction * shorter);
    for (int gy = 0; gy < 5; ++gy) {
      for (int gx = 0; gx < 5; ++gx) {
        const cv::Rect rect((image.cols - side) * gx / 4, (image.rows - side) * gy / 4, side, side);
        const int x0 = static_cast<int>(std::ceil(rect.x * scale / kBlock));
        const int y0 = static_cast<int>(std::ceil(rect.y * scale / kBlock));
        const int x1 = std::min(bw, static_cast<int>((rect.x + rect.width) * scale / kBlock));
        const int y1 = std::min(bh, static_cast<int>((rect.y + rect.height) * scale / kBlock));
        if (x1 <= x0 || y1 <= y0) continue;
        const double count = cv::sum(textured(cv::Rect(x0, y0, x1 - x0, y1 - y0)))[0];
        // Prefer the larger crop on near ties (more variety per repeat).
        const double score = count / ((x1 - x0) * (y1 - y0)) + (fraction == 1.0 ? 0.02 : 0.0);
        if (score > best_score) {
          best_score = score;
          best = rect;
        }
      }
    }
  }
  return image(best);
}

/// The wallpaper's image whose smaller side is the smallest one >= `size` (or the largest).
std::optional<fs::path> pickWallpaperImage(const fs::path& folder, int size) {
  std::error_code ec;
  const fs::path images = folder / "contents" / "images";
  if (!fs::is_directory(images, ec)) return std::nullopt;
  std::vector<std::pair<int, fs::path>> candidates;
  for (const auto& entry : fs::directory_iterator(images, ec)) {
    const std::string stem = entry.path().stem().string();
    int w = 0, h = 0;
    if (std::sscanf(stem.c_str(), "%dx%d", &w, &h) != 2) continue;
    candidates.emplace_back(std::min(w, h), entry.path());
  }
  if (candidates.empty()) return std::nullopt;
  std::sort(candidates.begin(), candidates.end());
  for (const auto& [side, path] : candidates)
    if (side >= size) return path;
  return candidates.back().second;
}

std::uint32_t readBigEndian32(const unsigned char* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | static_cast<std::uint32_t>(p[3]);
}

}  // namespace

cv::Mat readGimpPattern(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, "cannot open GIMP pattern");
  std::array<unsigned char, 24> header{};
  if (!in.read(reinterpret_cast<char*>(header.data()), header.size()))
    throw InputError(path.string(), 0, "GIMP pattern: file shorter than its header");
  const std::uint32_t header_size = readBigEndian32(header.data());
  const std::uint32_t width = readBigEndian32(header.data() + 8);
  const std::uint32_t height = readBigEndian32(header.data() + 12);
  const std::uint32_t bytes = readBigEndian32(header.data() + 16);
  if (std::string(reinterpret_cast<const char*>(header.data() + 20), 4) != "GPAT")
    throw InputError(path.string(), 0, "GIMP pattern: missing GPAT magic");
  if (header_size < 24 || width == 0 || height == 0 || width > 8192 || height > 8192 || bytes < 1 || bytes > 4)
    throw InputError(path.string(), 0,
                     fmt::format("GIMP pattern: bad header ({}x{}, {} bytes per pixel)", width, height, bytes));
  in.seekg(header_size);
  std::vector<unsigned char> pixels(static_cast<std::size_t>(width) * height * bytes);
  if (!in.read(reinterpret_cast<char*>(pixels.data()), static_cast<std::streamsize>(pixels.size())))
    throw InputError(path.string(), 0, "GIMP pattern: pixel data is truncated");
  const int types[5] = {0, CV_8UC1, CV_8UC2, CV_8UC3, CV_8UC4};
  const cv::Mat raw(static_cast<int>(height), static_cast<int>(width), types[bytes], pixels.data());
  cv::Mat grey;
  switch (bytes) {
    case 1:
      grey = raw.clone();
      break;
    case 2:
      cv::extractChannel(raw, grey, 0);
      break;
    case 3:
      cv::cvtColor(raw, grey, cv::COLOR_RGB2GRAY);
      break;
    default:
      cv::cvtColor(raw, grey, cv::COLOR_RGBA2GRAY);
      break;
  }
  return grey;
}

cv::Mat makePaintTexture(int size, std::uint64_t seed, std::uint64_t index, double level, double noise) {
  CounterRng rng(seed, RandomStream::kPaint, index);
  // Half the variance in blotches a few texture-tenths across (uneven paint, dirt), half in
  // grain a texel or two across.
  cv::Mat coarse(8, 8, CV_32F), fine(size, size, CV_32F);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) coarse.at<float>(y, x) = static_cast<float>(rng.normal());
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) fine.at<float>(y, x) = static_cast<float>(rng.normal());
  cv::Mat up;
  cv::resize(coarse, up, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REFLECT);
  cv::Scalar mean_up, std_up, mean_fine, std_fine;
  cv::meanStdDev(up, mean_up, std_up);
  cv::meanStdDev(fine, mean_fine, std_fine);
  const double a = noise * std::sqrt(0.5) / std::max(std_up[0], 1e-9);
  const double b = noise * std::sqrt(0.5) / std::max(std_fine[0], 1e-9);
  cv::Mat out = level * (1.0 + a * (up - mean_up[0]) + b * (fine - mean_fine[0]));
  cv::max(out, 0.0, out);
  cv::min(out, 1.0, out);
  return out;
}

cv::Mat makeProceduralTexture(int size, std::uint64_t seed, std::uint64_t index) {
  CounterRng rng(seed, RandomStream::kTexture, index);
  // Value noise: random lattices of increasing density, bicubically upsampled and summed
  // with weights halving per octave (a 1/f spectrum, like natural images).
  cv::Mat noise = cv::Mat::zeros(size, size, CV_32F);
  double weight = 1.0, total_weight = 0.0;
  for (int cells = 4; cells <= size / 2; cells *= 2) {
    cv::Mat lattice(cells, cells, CV_32F);
    for (int y = 0; y < cells; ++y)
      for (int x = 0; x < cells; ++x) lattice.at<float>(y, x) = static_cast<float>(rng.uniform());
    cv::Mat up;
    cv::resize(lattice, up, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
    noise += weight * up;
    total_weight += weight;
    weight *= 0.6;
  }
  noise /= total_weight;
  // Shapes drawn at twice the resolution on 8 bits (OpenCV anti-aliases 8-bit only), then
  // area-downsampled: straight edges and corners for the detectors, at many sizes.
  const int big = 2 * size;
  cv::Mat canvas;
  noise.convertTo(canvas, CV_8U, 255.0);
  cv::resize(canvas, canvas, cv::Size(big, big), 0, 0, cv::INTER_LINEAR);
  const int shapes = 90;
  for (int i = 0; i < shapes; ++i) {
    const double scale = std::pow(2.0, rng.uniform(-4.5, -1.2));  // fraction of the side
    const int extent = std::max(4, static_cast<int>(scale * big));
    const cv::Point centre(static_cast<int>(rng.below(static_cast<std::uint64_t>(big))),
                           static_cast<int>(rng.below(static_cast<std::uint64_t>(big))));
    const cv::Scalar value(static_cast<double>(rng.below(256)));
    switch (rng.below(3)) {
      case 0: {
        const cv::RotatedRect rect(
            cv::Point2f(static_cast<float>(centre.x), static_cast<float>(centre.y)),
            cv::Size2f(static_cast<float>(extent), static_cast<float>(extent * rng.uniform(0.3, 1.0))),
            static_cast<float>(rng.uniform(0.0, 180.0)));
        cv::Point2f corners[4];
        rect.points(corners);
        std::vector<cv::Point> polygon;
        for (const auto& c : corners) polygon.emplace_back(static_cast<int>(c.x), static_cast<int>(c.y));
        cv::fillConvexPoly(canvas, polygon, value, cv::LINE_AA);
        break;
      }
      case 1:
        cv::circle(canvas, centre, extent / 2, value, cv::FILLED, cv::LINE_AA);
        break;
      default: {
        const cv::Point end(centre.x + static_cast<int>(rng.uniform(-1.0, 1.0) * extent),
                            centre.y + static_cast<int>(rng.uniform(-1.0, 1.0) * extent));
        cv::line(canvas, centre, end, value, std::max(2, extent / 12), cv::LINE_AA);
        break;
      }
    }
  }
  cv::Mat small;
  cv::resize(canvas, small, cv::Size(size, size), 0, 0, cv::INTER_AREA);
  cv::Mat out;
  small.convertTo(out, CV_32F, 1.0 / 255.0);
  return out;
}

std::size_t TextureLibrary::add(const cv::Mat& image, std::string name, TextureKind kind) {
  textures_.emplace_back(image);
  names_.push_back(std::move(name));
  kinds_.push_back(kind);
  return textures_.size() - 1;
}

std::vector<std::size_t> TextureLibrary::largeTextures() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < kinds_.size(); ++i)
    if (kinds_[i] != TextureKind::kPattern && kinds_[i] != TextureKind::kPaint) out.push_back(i);
  return out;
}

std::vector<std::size_t> TextureLibrary::paintTextures() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < kinds_.size(); ++i)
    if (kinds_[i] == TextureKind::kPaint) out.push_back(i);
  return out;
}

std::vector<std::size_t> TextureLibrary::smallTextures() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < kinds_.size(); ++i)
    if (kinds_[i] == TextureKind::kPattern) out.push_back(i);
  return out.empty() ? largeTextures() : out;
}

TextureLibrary TextureLibrary::procedural(int count, int size, std::uint64_t seed, const TextureConfig& config) {
  if (!isPowerOfTwo(size) || size < 16)
    throw std::invalid_argument("procedural texture size must be a power of two >= 16");
  TextureLibrary library;
  for (int i = 0; i < count; ++i) {
    const cv::Mat image = makeProceduralTexture(size, seed, static_cast<std::uint64_t>(i));
    cv::Mat grey8;
    image.convertTo(grey8, CV_8U, 255.0);
    library.add(toReflectance(grey8, config.reflectance_min, config.reflectance_max), fmt::format("procedural-{}", i),
                TextureKind::kProcedural);
  }
  return library;
}

TextureLibrary TextureLibrary::load(const TextureConfig& config, std::uint64_t seed) {
  for (const int s : {config.photo_size, config.pattern_size, config.procedural_size})
    if (!isPowerOfTwo(s) || s < 16)
      throw std::invalid_argument(fmt::format("texture size {} is not a power of two", s));
  if (config.source == TextureSource::kProcedural)
    return procedural(config.procedural_count, config.procedural_size, seed, config);

  TextureLibrary library;
  std::error_code ec;
  for (const auto& name : config.wallpapers) {
    const auto file = pickWallpaperImage(config.wallpaper_folder / name, config.photo_size);
    if (!file) continue;
    const cv::Mat image = cv::imread(file->string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      spdlog::warn("sim: cannot decode {}; skipped", file->string());
      continue;
    }
    cv::Mat square;
    cv::resize(mostTexturedSquare(image), square, cv::Size(config.photo_size, config.photo_size), 0, 0, cv::INTER_AREA);
    library.add(toReflectance(square, config.reflectance_min, config.reflectance_max), name, TextureKind::kPhoto);
  }
  const std::size_t photos = library.size();
  if (photos > 0) {
    for (const auto& category : config.pattern_categories) {
      const fs::path folder = config.pattern_folder / category;
      if (!fs::is_directory(folder, ec)) continue;
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(folder, ec))
        if (entry.path().extension() == ".pat") files.push_back(entry.path());
      std::sort(files.begin(), files.end());  // directory order is not deterministic
      for (const auto& file : files) {
        const cv::Mat grey = readGimpPattern(file);
        if (std::min(grey.cols, grey.rows) < 48) continue;  // too small to carry detail
        cv::Mat square;
        cv::resize(squareCrop(grey), square, cv::Size(config.pattern_size, config.pattern_size), 0, 0, cv::INTER_CUBIC);
        library.add(toReflectance(square, config.reflectance_min, config.reflectance_max),
                    category + "/" + file.stem().string(), TextureKind::kPattern);
      }
    }
  }
  if (photos == 0) {
    if (config.source == TextureSource::kPhotos)
      throw ConfigError("-", "scene.textures.source",
                        fmt::format("no photographs found in {} (install plasma-workspace-wallpapers)",
                                    config.wallpaper_folder.string()));
    spdlog::info("sim: no photographs in {}; using procedural textures", config.wallpaper_folder.string());
    return procedural(config.procedural_count, config.procedural_size, seed, config);
  }
  spdlog::info("sim: {} photo and {} pattern textures", photos, library.size() - photos);
  return library;
}

}  // namespace supervins::sim

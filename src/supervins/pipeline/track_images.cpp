#include "supervins/pipeline/track_images.h"

#include <algorithm>
#include <array>
#include <exception>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace supervins {

namespace {

// Colour of a track `length` frames long: red when new, green at the full history (BGR).
cv::Scalar trackColor(int length) {
  const double f = std::clamp((length - 1) / static_cast<double>(SnapshotTrack::kHistory - 1), 0.0, 1.0);
  return {0.0, 255.0 * f, 255.0 * (1.0 - f)};
}

}  // namespace

std::string encodeBase64(const std::vector<unsigned char>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (const int shift : {18, 12, 6, 0}) out.push_back(kAlphabet[(v >> shift) & 63]);
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = bytes[i] << 16;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back('=');
  }
  return out;
}

cv::Mat drawTracks(const cv::Mat& grey, const TrackSnapshot& snapshot, double scale) {
  cv::Mat small;
  if (scale == 1.0) {
    small = grey;
  } else {
    cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  }
  cv::Mat image;
  cv::cvtColor(small, image, small.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
  const auto pixel = [scale](const Eigen::Vector2f& uv) {
    // Pixel centres: a point at u in the full image is at (u + 0.5) * scale - 0.5 in the small one.
    return cv::Point2f(static_cast<float>((uv.x() + 0.5) * scale - 0.5),
                       static_cast<float>((uv.y() + 0.5) * scale - 0.5));
  };
  for (const SnapshotTrack& track : snapshot.tracks) {
    const cv::Scalar color = trackColor(track.length);
    for (int k = 1; k < track.length; ++k)
      cv::line(image, pixel(track.uv[static_cast<std::size_t>(k - 1)]), pixel(track.uv[static_cast<std::size_t>(k)]),
               color, 1, cv::LINE_AA);
    cv::circle(image, pixel(track.uv[0]), 2, color, cv::FILLED, cv::LINE_AA);
  }
  return image;
}

std::vector<SnapshotImage> renderSnapshotImages(const DatasetSource& dataset, const CameraCalibration& cam0,
                                                const std::vector<TrackSnapshot>& snapshots, int max_width) {
  std::vector<SnapshotImage> images;
  const auto& frames = dataset.frames();
  for (const TrackSnapshot& snapshot : snapshots) {
    SnapshotImage out;
    const auto it = std::lower_bound(frames.begin(), frames.end(), snapshot.t,
                                     [](const CameraFrameRef& f, TimestampNs t) { return f.t < t; });
    if (it == frames.end() || it->t != snapshot.t) {
      out.error = fmt::format("no frame at t = {} s in the dataset", formatSeconds(snapshot.t));
      images.push_back(std::move(out));
      continue;
    }
    try {
      const cv::Mat grey = dataset.loadFrameImage(*it, 0, cam0);
      const double scale = grey.cols > max_width ? static_cast<double>(max_width) / grey.cols : 1.0;
      const cv::Mat drawn = drawTracks(grey, snapshot, scale);
      std::vector<unsigned char> jpeg;
      cv::imencode(".jpg", drawn, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
      out.data_uri = "data:image/jpeg;base64," + encodeBase64(jpeg);
      out.width = drawn.cols;
      out.height = drawn.rows;
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    images.push_back(std::move(out));
  }
  return images;
}

}  // namespace supervins

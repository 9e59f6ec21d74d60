#include "supervins/io/euroc_dataset.h"

#include <algorithm>
#include <cstdlib>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/common/error.h"
#include "supervins/common/text_file.h"

namespace supervins {

namespace fs = std::filesystem;

namespace {

// Stereo partners are taken at the same instant; allow for stamps written by different clocks.
constexpr TimestampNs kStereoPairingToleranceNs = 1'000'000;

fs::path findMav0(const fs::path& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(root.string(), 0, "dataset folder does not exist");
  if (fs::is_directory(root / "mav0", ec)) return root / "mav0";
  if (fs::is_directory(root / "cam0", ec)) return root;
  throw InputError(root.string(), 0, "not an EuRoC/ASL dataset: no mav0/ (or cam0/) folder inside");
}

void requireFolder(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder.string(), 0, "folder is missing");
}

struct ListedImage {
  TimestampNs t;
  fs::path path;
};

std::vector<ListedImage> readImageList(const fs::path& sensor_folder, std::size_t& missing) {
  requireFolder(sensor_folder);
  requireFolder(sensor_folder / "data");
  TextRowReader rows(sensor_folder / "data.csv");
  std::vector<ListedImage> images;
  missing = 0;
  std::error_code ec;
  TimestampNs previous = 0;
  bool first = true;
  while (rows.next()) {
    rows.expectFields(2);
    const TimestampNs t = rows.integer(0);
    if (!first && t == previous) rows.fail(fmt::format("duplicate time stamp {}", t));
    if (!first && t < previous)
      rows.fail(fmt::format("time stamp {} is earlier than the previous line's {}", t, previous));
    previous = t;
    first = false;
    const std::string name(rows.field(1));
    if (name.find("..") != std::string::npos || (!name.empty() && name.front() == '/'))
      rows.fail(fmt::format("image name '{}' must be a file inside data/", name));
    const fs::path path = sensor_folder / "data" / name;
    if (!fs::is_regular_file(path, ec)) {
      ++missing;
      continue;
    }
    images.push_back({t, path});
  }
  if (missing > 0) spdlog::warn("{}: {} listed frames have no image file in data/; skipped", rows.path(), missing);
  return images;
}

std::vector<ImuSample> readImu(const fs::path& folder) {
  requireFolder(folder);
  TextRowReader rows(folder / "data.csv");
  std::vector<ImuSample> samples;
  while (rows.next()) {
    rows.expectFields(7);
    ImuSample s;
    s.t = rows.integer(0);
    if (!samples.empty() && s.t == samples.back().t) rows.fail(fmt::format("duplicate time stamp {}", s.t));
    if (!samples.empty() && s.t < samples.back().t)
      rows.fail(fmt::format("time stamp {} is earlier than the previous line's {}", s.t, samples.back().t));
    // A NaN or inf reading is a sensor fault, not a malformed file: the estimator drops such
    // samples and counts them (EstimatorFaultCounts), as it would on a live stream.
    constexpr auto kAny = TextRowReader::NonFinite::kAccept;
    s.gyro = {rows.number(1, kAny), rows.number(2, kAny), rows.number(3, kAny)};
    s.accel = {rows.number(4, kAny), rows.number(5, kAny), rows.number(6, kAny)};
    samples.push_back(s);
  }
  if (samples.empty()) throw InputError(rows.path(), 0, "no IMU samples");
  return samples;
}

}  // namespace

EurocDataset::EurocDataset(const fs::path& root, const EurocDatasetOptions& options) : mav0_(findMav0(root)) {
  requireFolder(mav0_ / "cam0");
  cam0_ = readCameraSensorYaml(mav0_ / "cam0" / "sensor.yaml");
  const auto left = readImageList(mav0_ / "cam0", missing_images_);
  if (left.empty()) throw InputError((mav0_ / "cam0" / "data.csv").string(), 0, "no frames with an image file");

  std::error_code ec;
  std::vector<ListedImage> right;
  if (options.use_cam1 && fs::is_directory(mav0_ / "cam1", ec)) {
    cam1_ = readCameraSensorYaml(mav0_ / "cam1" / "sensor.yaml");
    std::size_t missing_right = 0;
    right = readImageList(mav0_ / "cam1", missing_right);
    missing_images_ += missing_right;
  }

  frames_.reserve(left.size());
  std::size_t without_partner = 0;
  std::size_t r = 0;
  for (const auto& l : left) {
    CameraFrameRef frame;
    frame.t = l.t;
    frame.index = frames_.size();
    frame.left = l.path;
    if (cam1_) {
      while (r < right.size() && right[r].t < l.t - kStereoPairingToleranceNs) ++r;
      if (r < right.size() && std::llabs(right[r].t - l.t) <= kStereoPairingToleranceNs) {
        frame.right = right[r].path;
        ++r;
      } else {
        ++without_partner;
      }
    }
    frames_.push_back(std::move(frame));
  }
  if (cam1_) {
    const std::size_t paired = frames_.size() - without_partner;
    if (without_partner > 0)
      spdlog::warn("{}: {} cam0 frames have no cam1 image at the same time; they are used as monocular frames",
                   mav0_.string(), without_partner);
    if (right.size() > paired)
      spdlog::warn("{}: {} cam1 frames have no cam0 partner; skipped", mav0_.string(), right.size() - paired);
  }

  if (options.require_imu || fs::exists(mav0_ / "imu0", ec)) {
    imu_calibration_ = readImuSensorYaml(mav0_ / "imu0" / "sensor.yaml");
    imu_ = readImu(mav0_ / "imu0");
  }

  if (options.ground_truth_file) {
    const fs::path& gt = *options.ground_truth_file;
    if (gt.extension() == ".csv") {
      ground_truth_ = readEurocStates(gt);
    } else {
      std::vector<GroundTruthState> states;
      for (const auto& pose : readTum(gt)) {
        GroundTruthState state;
        state.pose = pose;
        states.push_back(state);
      }
      ground_truth_ = std::move(states);
    }
  } else if (fs::is_regular_file(mav0_ / "state_groundtruth_estimate0" / "data.csv", ec)) {
    ground_truth_ = readEurocStates(mav0_ / "state_groundtruth_estimate0" / "data.csv");
  }
}

const char* toString(ImageFault fault) {
  switch (fault) {
    case ImageFault::kNone:
      return "ok";
    case ImageFault::kUndecodable:
      return "undecodable";
    case ImageFault::kNot8Bit:
      return "not_8bit";
    case ImageFault::kWrongSize:
      return "wrong_size";
  }
  return "unknown";
}

LoadedImage EurocDataset::tryLoadImage(const fs::path& path, const CameraCalibration& calibration) const {
  LoadedImage out;
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    out.fault = ImageFault::kUndecodable;
    out.message = "cannot decode image";
    return out;
  }
  if (image.depth() != CV_8U) {
    out.fault = ImageFault::kNot8Bit;
    out.message = "expected an 8-bit image";
    return out;
  }
  if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2GRAY);
  if (image.cols != calibration.width || image.rows != calibration.height) {
    out.fault = ImageFault::kWrongSize;
    out.message = fmt::format("image is {}x{}, but sensor.yaml gives resolution {}x{}", image.cols, image.rows,
                              calibration.width, calibration.height);
    return out;
  }
  out.image = std::move(image);
  return out;
}

cv::Mat EurocDataset::loadImage(const fs::path& path, const CameraCalibration& calibration) const {
  LoadedImage loaded = tryLoadImage(path, calibration);
  if (loaded.fault != ImageFault::kNone) throw InputError(path.string(), 0, loaded.message);
  return std::move(loaded.image);
}

std::optional<SensorEvent> EurocDataset::Stream::next() {
  const auto& imu = dataset_.imu_;
  const auto& frames = dataset_.frames_;
  const bool have_imu = imu_index_ < imu.size();
  const bool have_frame = frame_index_ < frames.size();
  if (!have_imu && !have_frame) return std::nullopt;
  if (have_imu && (!have_frame || imu[imu_index_].t <= frames[frame_index_].t)) return imu[imu_index_++];
  return frames[frame_index_++];
}

}  // namespace supervins

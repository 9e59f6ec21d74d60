#include "supervins/bag/bag_conversion.h"

#include <chrono>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <spdlog/spdlog.h>
#include <std_msgs/String.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/bag/bag_layout.h"
#include "supervins/bag/ros_messages.h"
#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/trajectory_io.h"

namespace supervins {

namespace fs = std::filesystem;
using bag_detail::toRosTime;

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string readWholeFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, "cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::uintmax_t sizeOf(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return fs::file_size(path, ec);
  std::uintmax_t total = 0;
  for (const auto& entry : fs::recursive_directory_iterator(path, ec))
    if (entry.is_regular_file(ec)) total += entry.file_size(ec);
  return total;
}

/// Progress lines every `interval` seconds of wall time.
class Progress {
 public:
  Progress(std::string what, std::size_t total, double interval)
      : what_(std::move(what)), total_(total), interval_(interval), start_(Clock::now()), last_(start_) {}
  void tick(std::size_t done) {
    if (interval_ <= 0.0) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < interval_) return;
    last_ = now;
    spdlog::info("convert: {}: {} of {} frames ({:.0f} %, {:.1f} s)", what_, done, total_,
                 100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::size_t>(total_, 1)),
                 secondsSince(start_));
  }

 private:
  std::string what_;
  std::size_t total_;
  double interval_;
  Clock::time_point start_;
  Clock::time_point last_;
};

sensor_msgs::Imu imuMessage(const ImuSample& s) {
  sensor_msgs::Imu m;
  m.header.stamp = toRosTime(s.t);
  m.header.frame_id = bag_layout::kBodyFrame;
  m.orientation.w = 1.0;
  m.orientation_covariance[0] = -1.0;  // REP 145: no orientation estimate
  m.angular_velocity.x = s.gyro.x();
  m.angular_velocity.y = s.gyro.y();
  m.angular_velocity.z = s.gyro.z();
  m.linear_acceleration.x = s.accel.x();
  m.linear_acceleration.y = s.accel.y();
  m.linear_acceleration.z = s.accel.z();
  return m;
}

geometry_msgs::TransformStamped groundTruthMessage(const StampedPose& pose) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = toRosTime(pose.t);
  m.header.frame_id = bag_layout::kWorldFrame;
  m.child_frame_id = bag_layout::kBodyFrame;
  m.transform.translation.x = pose.p.x();
  m.transform.translation.y = pose.p.y();
  m.transform.translation.z = pose.p.z();
  m.transform.rotation.w = pose.q.w();
  m.transform.rotation.x = pose.q.x();
  m.transform.rotation.y = pose.q.y();
  m.transform.rotation.z = pose.q.z();
  return m;
}

std_msgs::String textMessage(const std::string& text) {
  std_msgs::String m;
  m.data = text;
  return m;
}

// Camera rate from the frame stamps, for a sensor.yaml made from a config's calibration.
double frameRate(const std::vector<CameraFrameRef>& frames) {
  if (frames.size() < 2) return 20.0;
  return static_cast<double>(frames.size() - 1) / toSeconds(frames.back().t - frames.front().t);
}

}  // namespace

ConversionSummary convertFolderToBag(const EurocDataset& folder, const fs::path& bag_file,
                                     const FolderToBagOptions& options) {
  const auto start = Clock::now();
  ConversionSummary summary;
  const fs::path partial = bag_file.string() + ".partial";
  const std::string gt_topic =
      options.topics.ground_truth.empty() ? std::string(bag_layout::kGroundTruth) : options.topics.ground_truth;
  try {
    rosbag::Bag bag(partial.string(), rosbag::bagmode::Write);
    switch (options.compression) {
      case BagCompression::kNone:
        bag.setCompression(rosbag::compression::Uncompressed);
        break;
      case BagCompression::kLz4:
        bag.setCompression(rosbag::compression::LZ4);
        break;
      case BagCompression::kBz2:
        bag.setCompression(rosbag::compression::BZ2);
        break;
    }
    const auto& frames = folder.frames();
    const auto& imu = folder.imu();
    TimestampNs first = frames.front().t;
    if (!imu.empty()) first = std::min(first, imu.front().t);
    // The calibration first, stamped at the start, so that a player sees it before the data.
    const ros::Time t0 = toRosTime(first);
    if (options.write_calibration) {
      bag.write(bag_layout::kCalibrationCam0, t0, textMessage(readWholeFile(folder.root() / "cam0" / "sensor.yaml")));
      if (folder.isStereo())
        bag.write(bag_layout::kCalibrationCam1, t0, textMessage(readWholeFile(folder.root() / "cam1" / "sensor.yaml")));
      std::error_code ec;
      if (fs::is_regular_file(folder.root() / "imu0" / "sensor.yaml", ec))
        bag.write(bag_layout::kCalibrationImu0, t0, textMessage(readWholeFile(folder.root() / "imu0" / "sensor.yaml")));
    }

    const std::vector<GroundTruthState> no_ground_truth;
    const auto& gt = folder.groundTruth() && options.write_ground_truth ? *folder.groundTruth() : no_ground_truth;
    std::size_t gt_index = 0;
    const auto writeGroundTruthUpTo = [&](TimestampNs t) {
      for (; gt_index < gt.size() && gt[gt_index].pose.t <= t; ++gt_index) {
        const auto& pose = gt[gt_index].pose;
        bag.write(gt_topic, toRosTime(pose.t), groundTruthMessage(pose));
        ++summary.ground_truth;
      }
    };

    Progress progress(bag_file.filename().string(), frames.size(), options.progress_interval_s);
    auto stream = folder.stream();
    while (auto event = stream.next()) {
      if (const auto* s = std::get_if<ImuSample>(&*event)) {
        writeGroundTruthUpTo(s->t);
        bag.write(options.topics.imu, toRosTime(s->t), imuMessage(*s));
        ++summary.imu_samples;
        continue;
      }
      const auto& frame = std::get<CameraFrameRef>(*event);
      writeGroundTruthUpTo(frame.t);
      ++summary.frames;
      progress.tick(summary.frames);
      // Both images or neither: the folder's stereo run skips a frame with a bad image.
      const bool with_right = folder.isStereo() && frame.right;
      LoadedImage images[2];
      bool usable = true;
      for (int camera = 0; camera < (with_right ? 2 : 1) && usable; ++camera) {
        images[camera] = folder.tryLoadFrameImage(frame, camera, camera == 0 ? folder.cam0() : *folder.cam1());
        if (images[camera].fault != ImageFault::kNone) {
          spdlog::warn("convert: {}: {}; the frame is left out of the bag",
                       (camera == 0 ? frame.left : *frame.right).string(), images[camera].message);
          ++summary.images_skipped;
          usable = false;
        }
      }
      if (!usable) continue;
      const ros::Time stamp = toRosTime(frame.t);
      bag.write(options.topics.image0, stamp,
                bag_detail::monoImageMessage(images[0].image, frame.t, bag_layout::kCam0Frame));
      ++summary.images;
      if (with_right) {
        bag.write(options.topics.image1, stamp,
                  bag_detail::monoImageMessage(images[1].image, frame.t, bag_layout::kCam1Frame));
        ++summary.images;
      }
    }
    writeGroundTruthUpTo(std::numeric_limits<TimestampNs>::max());
    bag.close();
  } catch (const rosbag::BagException& e) {
    fs::remove(partial);
    throw InputError(bag_file.string(), 0, fmt::format("cannot write the bag: {}", e.what()));
  } catch (...) {
    std::error_code ec;
    fs::remove(partial, ec);
    throw;
  }
  fs::rename(partial, bag_file);
  summary.bytes = sizeOf(bag_file);
  summary.seconds = secondsSince(start);
  return summary;
}

ConversionSummary convertBagToFolder(const BagDataset& bag, const fs::path& out_root,
                                     const BagToFolderOptions& options) {
  const auto start = Clock::now();
  ConversionSummary summary;
  std::error_code ec;
  if (fs::exists(out_root, ec))
    throw InputError(out_root.string(), 0, "already exists; convert writes a new folder (remove it first)");
  if (!bag.shipsCalibration() && !(bag.cam0().intrinsics[0] > 0.0))
    throw InputError(bag.name(), 0,
                     "the bag carries no calibration: give a --config with cam0_calib and body_T_cam0 (its "
                     "sensor.yaml files are made from it)");
  const std::string imu_text = bag.calibrationText("imu0");
  if (imu_text.empty() && !options.imu_calibration && !bag.imu().empty())
    throw InputError(bag.name(), 0, "the bag carries no IMU calibration: give a --config with the IMU noise");

  const fs::path partial = out_root.string() + ".partial";
  fs::remove_all(partial, ec);
  try {
    const fs::path mav0 = partial / "mav0";
    const auto& frames = bag.frames();
    const bool stereo = bag.isStereo();
    for (int camera = 0; camera < (stereo ? 2 : 1); ++camera) {
      const std::string sensor = fmt::format("cam{}", camera);
      fs::create_directories(mav0 / sensor / "data");
      const std::string text = bag.calibrationText(sensor);
      if (!text.empty()) {
        writeFileAtomically(mav0 / sensor / "sensor.yaml", [&](std::ostream& out) { out << text; });
      } else {
        CameraCalibration calibration = camera == 0 ? bag.cam0() : *bag.cam1();
        if (!(calibration.rate_hz > 0.0)) calibration.rate_hz = frameRate(frames);
        writeCameraSensorYaml(
            mav0 / sensor / "sensor.yaml", calibration,
            fmt::format("made by supervins convert from the config's calibration for {}", bag.name()));
      }
    }
    Progress progress(out_root.filename().string(), frames.size(), options.progress_interval_s);
    std::string list0 = "#timestamp [ns],filename\n";
    std::string list1 = list0;
    for (const CameraFrameRef& frame : frames) {
      ++summary.frames;
      progress.tick(summary.frames);
      for (int camera = 0; camera < 2; ++camera) {
        if (camera == 1 && !(stereo && frame.right)) continue;
        const CameraCalibration& calibration = camera == 0 ? bag.cam0() : *bag.cam1();
        LoadedImage loaded = bag.tryLoadFrameImage(frame, camera, calibration);
        if (loaded.fault != ImageFault::kNone) {
          spdlog::warn("convert: {}: {}; left out of the folder", (camera == 0 ? frame.left : *frame.right).string(),
                       loaded.message);
          ++summary.images_skipped;
          if (camera == 0) break;
          continue;
        }
        const std::string name = fmt::format("{}.png", frame.t);
        const fs::path file = mav0 / fmt::format("cam{}", camera) / "data" / name;
        if (!cv::imwrite(file.string(), loaded.image)) throw InputError(file.string(), 0, "cannot write the image");
        (camera == 0 ? list0 : list1) += fmt::format("{},{}\n", frame.t, name);
        ++summary.images;
      }
    }
    writeFileAtomically(mav0 / "cam0" / "data.csv", [&](std::ostream& out) { out << list0; });
    if (stereo) writeFileAtomically(mav0 / "cam1" / "data.csv", [&](std::ostream& out) { out << list1; });
    if (!bag.imu().empty()) {
      fs::create_directories(mav0 / "imu0");
      writeEurocImu(mav0 / "imu0" / "data.csv", bag.imu());
      if (!imu_text.empty()) {
        writeFileAtomically(mav0 / "imu0" / "sensor.yaml", [&](std::ostream& out) { out << imu_text; });
      } else {
        writeImuSensorYaml(mav0 / "imu0" / "sensor.yaml", *options.imu_calibration,
                           fmt::format("made by supervins convert from the config's IMU noise for {}", bag.name()));
      }
      summary.imu_samples = bag.imu().size();
    }
    if (bag.groundTruth() && !bag.groundTruth()->empty()) {
      fs::create_directories(mav0 / "state_groundtruth_estimate0");
      writeEurocStates(mav0 / "state_groundtruth_estimate0" / "data.csv", *bag.groundTruth());
      summary.ground_truth = bag.groundTruth()->size();
    }
  } catch (...) {
    fs::remove_all(partial, ec);
    throw;
  }
  fs::rename(partial, out_root);
  summary.bytes = sizeOf(out_root);
  summary.seconds = secondsSince(start);
  return summary;
}

}  // namespace supervins

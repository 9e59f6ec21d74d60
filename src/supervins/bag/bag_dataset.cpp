#include "supervins/bag/bag_dataset.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <spdlog/spdlog.h>
#include <std_msgs/String.h>
#include <opencv2/imgcodecs.hpp>

#include "supervins/bag/bag_layout.h"
#include "supervins/bag/ros_messages.h"
#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"

namespace supervins {

namespace fs = std::filesystem;
using bag_detail::fromRosTime;

namespace {

// Stereo partners are taken at the same instant (as EurocDataset pairs them).
constexpr TimestampNs kStereoPairingToleranceNs = 1'000'000;

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedImageType = "sensor_msgs/CompressedImage";
constexpr const char* kImuType = "sensor_msgs/Imu";
constexpr const char* kStringType = "std_msgs/String";
// Ground-truth types in the order a topic is picked when none is named.
const std::vector<std::string>& groundTruthTypes() {
  static const std::vector<std::string> types = {"geometry_msgs/TransformStamped", "geometry_msgs/PoseStamped",
                                                 "nav_msgs/Odometry", "geometry_msgs/PointStamped"};
  return types;
}

struct StampedMessage {
  TimestampNs t;
  rosbag::MessageInstance message;
};

std::string listTopics(const std::vector<BagTopicInfo>& topics) {
  if (topics.empty()) return "the bag has no topics";
  std::string out = "the bag has";
  for (std::size_t i = 0; i < topics.size(); ++i)
    out +=
        fmt::format("{} {} ({}, {} messages)", i == 0 ? "" : ",", topics[i].topic, topics[i].type, topics[i].messages);
  return out;
}

StampedPose stampedPose(const ros::Time& t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  StampedPose pose;
  pose.t = fromRosTime(t);
  pose.p = p;
  pose.q = q.normalized();
  return pose;
}

}  // namespace

struct BagDataset::Impl {
  fs::path file;
  BagDatasetOptions options;
  rosbag::Bag bag;
  mutable std::mutex read_mutex;  // rosbag::Bag reads through shared buffers

  std::vector<BagTopicInfo> topics;
  BagReadCounts counts;
  std::string ground_truth_topic;
  std::string image0_encoding;
  std::map<std::string, std::string> calibration_texts;
  bool compressed[2] = {false, false};
  int image_width[2] = {0, 0};
  int image_height[2] = {0, 0};

  CameraCalibration cam0;
  std::optional<CameraCalibration> cam1;
  ImuCalibration imu_calibration;
  bool ships_calibration = false;
  bool has_right_frames = false;

  std::vector<CameraFrameRef> frames;
  std::vector<rosbag::MessageInstance> left_messages;                  // one per frame
  std::vector<std::optional<rosbag::MessageInstance>> right_messages;  // one per frame
  std::vector<ImuSample> imu;
  std::optional<std::vector<GroundTruthState>> ground_truth;

  const BagTopicInfo* topic(const std::string& name) const {
    for (const auto& t : topics)
      if (t.topic == name) return &t;
    return nullptr;
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file.string(), 0, what); }

  void open();
  void listTopicsOfBag();
  const BagTopicInfo& requireTopic(const std::string& name, const std::string& key,
                                   const std::vector<std::string>& types) const;
  void pickGroundTruthTopic();
  void readMessages(const std::vector<std::string>& wanted);
  void pairFrames(const std::vector<StampedMessage>& left, const std::vector<StampedMessage>& right);
  void readCalibration();
  void readGroundTruthFile();
  std::string imageName(const std::string& topic, TimestampNs t) const {
    return fmt::format("{}:{}@{}", file.string(), topic, formatSeconds(t));
  }
};

void BagDataset::Impl::open() {
  // rosbag logs its errors through console_bridge before throwing them; they are reported here,
  // with the file, as InputErrors instead.
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) fail("bag file does not exist");
  try {
    bag.open(file.string(), rosbag::bagmode::Read);
  } catch (const rosbag::BagUnindexedException&) {
    fail(
        fmt::format("the bag has no index (its recording was interrupted, or the file is truncated); "
                    "`rosbag reindex {}` rebuilds it",
                    file.string()));
  } catch (const rosbag::BagException& e) {
    std::ifstream in(file, std::ios::binary);
    std::string magic(13, '\0');
    in.read(magic.data(), static_cast<std::streamsize>(magic.size()));
    if (magic != "#ROSBAG V2.0\n" && magic.rfind("#ROSBAG V1.2", 0) != 0)
      fail(fmt::format("not a ROS 1 bag ({})", e.what()));
    fail(
        fmt::format("cannot read the bag: {} (a truncated file or an interrupted recording; `rosbag reindex {}` "
                    "rebuilds the index of what was recorded)",
                    e.what(), file.string()));
  }
}

void BagDataset::Impl::listTopicsOfBag() {
  rosbag::View all(bag);
  std::map<std::string, BagTopicInfo> by_topic;
  for (const rosbag::ConnectionInfo* c : all.getConnections()) {
    BagTopicInfo& info = by_topic[c->topic];
    info.topic = c->topic;
    if (info.type.empty()) {
      info.type = c->datatype;
    } else if (info.type != c->datatype) {
      fail(fmt::format("topic '{}' carries two message types ({} and {})", c->topic, info.type, c->datatype));
    }
  }
  for (auto& [name, info] : by_topic) {
    info.messages = rosbag::View(bag, rosbag::TopicQuery(name)).size();
    topics.push_back(info);
  }
}

const BagTopicInfo& BagDataset::Impl::requireTopic(const std::string& name, const std::string& key,
                                                   const std::vector<std::string>& types) const {
  const BagTopicInfo* info = topic(name);
  if (info == nullptr || info->messages == 0)
    fail(fmt::format("no messages on topic '{}' ({}); {}", name, key, listTopics(topics)));
  if (std::find(types.begin(), types.end(), info->type) == types.end())
    fail(fmt::format("topic '{}' ({}) carries {}, expected {}", name, key, info->type, fmt::join(types, " or ")));
  return *info;
}

void BagDataset::Impl::pickGroundTruthTopic() {
  if (options.ground_truth_file) return;
  if (!options.topics.ground_truth.empty()) {
    requireTopic(options.topics.ground_truth, "--gt-topic", groundTruthTypes());
    ground_truth_topic = options.topics.ground_truth;
    return;
  }
  const BagTopicInfo* ours = topic(bag_layout::kGroundTruth);
  if (ours != nullptr && ours->messages > 0) {
    ground_truth_topic = ours->topic;
    return;
  }
  for (const std::string& type : groundTruthTypes()) {
    for (const BagTopicInfo& t : topics) {
      if (t.type == type && t.messages > 0) {
        ground_truth_topic = t.topic;
        // EuRoC's /vicon/... and /leica/position are the pose of a marker or a prism, not of the IMU.
        spdlog::warn(
            "{}: ground truth from {} ({}), taken as the IMU's pose; a Vicon marker's or Leica prism's "
            "differs by a lever arm of a few cm (EuRoC's state_groundtruth_estimate0/data.csv, given with "
            "--gt, is the IMU's){}",
            file.string(), t.topic, t.type,
            type == "geometry_msgs/PointStamped" ? "; a position only: rotation errors are meaningless" : "");
        return;
      }
    }
  }
}

void BagDataset::Impl::readMessages(const std::vector<std::string>& wanted) {
  const std::string& imu_topic = options.topics.imu;
  const std::string& left_topic = options.topics.image0;
  const std::string& right_topic = options.topics.image1;
  std::vector<StampedMessage> left;
  std::vector<StampedMessage> right;
  std::vector<GroundTruthState> gt;
  std::size_t gt_out_of_order = 0;

  rosbag::View view(bag, rosbag::TopicQuery(wanted));
  const std::size_t total = view.size();
  const auto start = std::chrono::steady_clock::now();
  auto last_progress = start;
  std::size_t done = 0;
  const std::string gt_type = ground_truth_topic.empty() ? std::string() : topic(ground_truth_topic)->type;

  for (const rosbag::MessageInstance& m : view) {
    ++done;
    if (options.progress_interval_s > 0.0) {
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_progress).count() >= options.progress_interval_s) {
        last_progress = now;
        spdlog::info("bag: {}: {} of {} messages read ({:.0f} %, {:.1f} s)", file.filename().string(), done, total,
                     100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::size_t>(total, 1)),
                     std::chrono::duration<double>(now - start).count());
      }
    }
    const std::string& t = m.getTopic();
    if (t == imu_topic) {
      const auto msg = m.instantiate<sensor_msgs::Imu>();
      if (!msg) fail(fmt::format("topic '{}': a message is not a sensor_msgs/Imu of this ROS version", t));
      ImuSample s;
      s.t = fromRosTime(msg->header.stamp);
      if (!imu.empty() && s.t <= imu.back().t) {
        ++counts.imu_out_of_order;
        continue;
      }
      s.gyro = {msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z};
      s.accel = {msg->linear_acceleration.x, msg->linear_acceleration.y, msg->linear_acceleration.z};
      imu.push_back(s);
    } else if (t == left_topic || t == right_topic) {
      const int camera = t == left_topic ? 0 : 1;
      std::vector<StampedMessage>& list = camera == 0 ? left : right;
      TimestampNs stamp = 0;
      if (compressed[camera]) {
        const auto info = m.instantiate<bag_detail::CompressedImageInfo>();
        if (!info) fail(fmt::format("topic '{}': a message is not a sensor_msgs/CompressedImage", t));
        stamp = fromRosTime(info->stamp);
        if (info->format.find("16") != std::string::npos)
          fail(
              fmt::format("topic '{}' holds 16-bit images (format '{}' at {} s): the front end needs 8-bit grey "
                          "images; convert them to mono8 first",
                          t, info->format, formatSeconds(stamp)));
        if (camera == 0 && image0_encoding.empty()) image0_encoding = info->format;
      } else {
        const auto info = m.instantiate<bag_detail::RawImageInfo>();
        if (!info) fail(fmt::format("topic '{}': a message is not a sensor_msgs/Image", t));
        stamp = fromRosTime(info->stamp);
        if (!bag_detail::isSupportedEncoding(info->encoding)) {
          const bool deep =
              info->encoding.find("16") != std::string::npos || info->encoding.find("32") != std::string::npos;
          fail(
              fmt::format("topic '{}' holds images of encoding '{}' (first at {} s): {}; supported: mono8, 8UC1, bgr8, "
                          "rgb8, bgra8, rgba8 and the 8-bit Bayer patterns",
                          t, info->encoding, formatSeconds(stamp),
                          deep ? "the front end needs 8-bit images, convert them to mono8 first" : "not supported"));
        }
        if (camera == 0 && image0_encoding.empty()) image0_encoding = info->encoding;
        if (image_width[camera] == 0) {
          image_width[camera] = static_cast<int>(info->width);
          image_height[camera] = static_cast<int>(info->height);
        }
      }
      if (!list.empty() && stamp <= list.back().t) {
        ++counts.frames_out_of_order;
        continue;
      }
      list.push_back({stamp, m});
    } else if (t == ground_truth_topic) {
      GroundTruthState s;
      if (gt_type == "geometry_msgs/TransformStamped") {
        const auto msg = m.instantiate<geometry_msgs::TransformStamped>();
        if (!msg) continue;
        const auto& tr = msg->transform;
        s.pose = stampedPose(msg->header.stamp, {tr.translation.x, tr.translation.y, tr.translation.z},
                             Eigen::Quaterniond(tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z));
      } else if (gt_type == "geometry_msgs/PoseStamped") {
        const auto msg = m.instantiate<geometry_msgs::PoseStamped>();
        if (!msg) continue;
        const auto& p = msg->pose;
        s.pose = stampedPose(msg->header.stamp, {p.position.x, p.position.y, p.position.z},
                             Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z));
      } else if (gt_type == "nav_msgs/Odometry") {
        const auto msg = m.instantiate<nav_msgs::Odometry>();
        if (!msg) continue;
        const auto& p = msg->pose.pose;
        s.pose = stampedPose(msg->header.stamp, {p.position.x, p.position.y, p.position.z},
                             Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z));
      } else {
        const auto msg = m.instantiate<geometry_msgs::PointStamped>();
        if (!msg) continue;
        s.pose =
            stampedPose(msg->header.stamp, {msg->point.x, msg->point.y, msg->point.z}, Eigen::Quaterniond::Identity());
      }
      if (!gt.empty() && s.pose.t <= gt.back().pose.t) {
        ++gt_out_of_order;
        continue;
      }
      gt.push_back(s);
    } else if (m.getDataType() == kStringType) {
      const auto msg = m.instantiate<std_msgs::String>();
      if (!msg) continue;
      if (t == bag_layout::kCalibrationCam0) calibration_texts["cam0"] = msg->data;
      if (t == bag_layout::kCalibrationCam1) calibration_texts["cam1"] = msg->data;
      if (t == bag_layout::kCalibrationImu0) calibration_texts["imu0"] = msg->data;
    }
  }
  if (options.progress_interval_s > 0.0 && std::chrono::steady_clock::now() - start > std::chrono::seconds(1))
    spdlog::info("bag: {}: {} messages read in {:.1f} s", file.filename().string(), total,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

  if (counts.imu_out_of_order > 0)
    spdlog::warn("{}: {} IMU messages on {} are not later than the one before; skipped", file.string(),
                 counts.imu_out_of_order, imu_topic);
  if (counts.frames_out_of_order > 0)
    spdlog::warn("{}: {} image messages are not later than the one before on their topic; skipped", file.string(),
                 counts.frames_out_of_order);
  if (gt_out_of_order > 0)
    spdlog::warn("{}: {} ground-truth messages on {} are not later than the one before; skipped", file.string(),
                 gt_out_of_order, ground_truth_topic);
  if (!gt.empty()) ground_truth = std::move(gt);
  if (left.empty()) fail(fmt::format("no usable image messages on topic '{}'", left_topic));
  if (options.require_imu && imu.empty()) fail(fmt::format("no usable IMU messages on topic '{}'", imu_topic));
  pairFrames(left, right);
}

void BagDataset::Impl::pairFrames(const std::vector<StampedMessage>& left, const std::vector<StampedMessage>& right) {
  frames.reserve(left.size());
  left_messages.reserve(left.size());
  right_messages.reserve(left.size());
  std::size_t r = 0;
  std::size_t paired = 0;
  for (const StampedMessage& l : left) {
    CameraFrameRef frame;
    frame.t = l.t;
    frame.index = frames.size();
    frame.left = imageName(options.topics.image0, l.t);
    left_messages.push_back(l.message);
    right_messages.emplace_back();
    if (!right.empty()) {
      while (r < right.size() && right[r].t < l.t - kStereoPairingToleranceNs) ++r;
      if (r < right.size() && std::llabs(right[r].t - l.t) <= kStereoPairingToleranceNs) {
        frame.right = imageName(options.topics.image1, right[r].t);
        right_messages.back().emplace(right[r].message);
        ++r;
        ++paired;
      } else {
        ++counts.cam0_without_partner;
      }
    }
    frames.push_back(std::move(frame));
  }
  has_right_frames = paired > 0;
  if (!right.empty()) {
    counts.cam1_without_partner = right.size() - paired;
    if (counts.cam0_without_partner > 0)
      spdlog::warn("{}: {} {} frames have no {} image at the same time; they are used as monocular frames",
                   file.string(), counts.cam0_without_partner, options.topics.image0, options.topics.image1);
    if (counts.cam1_without_partner > 0)
      spdlog::warn("{}: {} {} frames have no {} partner; skipped", file.string(), counts.cam1_without_partner,
                   options.topics.image1, options.topics.image0);
  }
}

void BagDataset::Impl::readCalibration() {
  const auto text = [&](const char* sensor) -> const std::string* {
    const auto it = calibration_texts.find(sensor);
    return it == calibration_texts.end() ? nullptr : &it->second;
  };
  if (const std::string* cam0_text = text("cam0")) {
    cam0 = readCameraSensorYaml(YamlFile::fromText(*cam0_text, file.string() + ":" + bag_layout::kCalibrationCam0));
    if (const std::string* imu_text = text("imu0"))
      imu_calibration =
          readImuSensorYaml(YamlFile::fromText(*imu_text, file.string() + ":" + bag_layout::kCalibrationImu0));
    const std::string* cam1_text = text("cam1");
    if (cam1_text != nullptr && has_right_frames)
      cam1 = readCameraSensorYaml(YamlFile::fromText(*cam1_text, file.string() + ":" + bag_layout::kCalibrationCam1));
    ships_calibration = true;
    return;
  }
  // No calibration in the bag: the images' size stands in until useCalibration().
  cam0.width = image_width[0];
  cam0.height = image_height[0];
  if (imu.size() > 1)
    imu_calibration.rate_hz = static_cast<double>(imu.size() - 1) / toSeconds(imu.back().t - imu.front().t);
}

void BagDataset::Impl::readGroundTruthFile() {
  const fs::path& gt_file = *options.ground_truth_file;
  if (gt_file.extension() == ".csv") {
    ground_truth = readEurocStates(gt_file);
    return;
  }
  std::vector<GroundTruthState> states;
  for (const auto& pose : readTum(gt_file)) {
    GroundTruthState state;
    state.pose = pose;
    states.push_back(state);
  }
  ground_truth = std::move(states);
}

BagDataset::BagDataset(const fs::path& file, const BagDatasetOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.file = file;
  d.options = options;
  d.open();
  try {
    d.listTopicsOfBag();
    const std::vector<std::string> image_types = {kImageType, kCompressedImageType};
    std::vector<std::string> wanted;
    d.compressed[0] = d.requireTopic(options.topics.image0, "image0_topic", image_types).type == kCompressedImageType;
    wanted.push_back(options.topics.image0);
    if (options.use_cam1 && d.topic(options.topics.image1) != nullptr) {
      d.compressed[1] = d.requireTopic(options.topics.image1, "image1_topic", image_types).type == kCompressedImageType;
      wanted.push_back(options.topics.image1);
    }
    if (options.require_imu || d.topic(options.topics.imu) != nullptr) {
      d.requireTopic(options.topics.imu, "imu_topic", {kImuType});
      wanted.push_back(options.topics.imu);
    }
    d.pickGroundTruthTopic();
    if (!d.ground_truth_topic.empty()) wanted.push_back(d.ground_truth_topic);
    for (const char* t : {bag_layout::kCalibrationCam0, bag_layout::kCalibrationCam1, bag_layout::kCalibrationImu0})
      if (d.topic(t) != nullptr) wanted.emplace_back(t);
    d.readMessages(wanted);
  } catch (const rosbag::BagException& e) {
    d.fail(fmt::format("cannot read the bag: {} (truncated or corrupt?)", e.what()));
  } catch (const ros::Exception& e) {
    d.fail(fmt::format("cannot read the bag: {} (truncated or corrupt?)", e.what()));
  }
  if (options.ground_truth_file) d.readGroundTruthFile();
  d.readCalibration();
  // A compressed image0 without calibration: its size is known once one image is decoded.
  if (d.cam0.width == 0 && d.compressed[0]) {
    const auto msg = d.left_messages.front().instantiate<sensor_msgs::CompressedImage>();
    const cv::Mat image = msg ? cv::imdecode(msg->data, cv::IMREAD_GRAYSCALE) : cv::Mat();
    d.cam0.width = image.cols;
    d.cam0.height = image.rows;
  }
}

BagDataset::~BagDataset() = default;

const fs::path& BagDataset::file() const {
  return impl_->file;
}
const std::vector<BagTopicInfo>& BagDataset::topics() const {
  return impl_->topics;
}
const BagReadCounts& BagDataset::readCounts() const {
  return impl_->counts;
}
const std::string& BagDataset::groundTruthTopic() const {
  return impl_->ground_truth_topic;
}
const std::string& BagDataset::image0Encoding() const {
  return impl_->image0_encoding;
}

std::string BagDataset::calibrationText(const std::string& sensor) const {
  const auto it = impl_->calibration_texts.find(sensor);
  return it == impl_->calibration_texts.end() ? std::string() : it->second;
}

void BagDataset::useCalibration(const CameraCalibration& cam0, const std::optional<CameraCalibration>& cam1) {
  if (impl_->ships_calibration) return;
  impl_->cam0 = cam0;
  impl_->cam1.reset();
  if (cam1 && impl_->has_right_frames) impl_->cam1 = cam1;
}

std::string BagDataset::name() const {
  return impl_->file.string();
}
const CameraCalibration& BagDataset::cam0() const {
  return impl_->cam0;
}
const std::optional<CameraCalibration>& BagDataset::cam1() const {
  return impl_->cam1;
}
const ImuCalibration& BagDataset::imuCalibration() const {
  return impl_->imu_calibration;
}
bool BagDataset::shipsCalibration() const {
  return impl_->ships_calibration;
}
const std::vector<CameraFrameRef>& BagDataset::frames() const {
  return impl_->frames;
}
const std::vector<ImuSample>& BagDataset::imu() const {
  return impl_->imu;
}
const std::optional<std::vector<GroundTruthState>>& BagDataset::groundTruth() const {
  return impl_->ground_truth;
}

LoadedImage BagDataset::tryLoadFrameImage(const CameraFrameRef& frame, int camera,
                                          const CameraCalibration& calibration) const {
  const Impl& d = *impl_;
  if (frame.index >= d.frames.size() || (camera == 1 && !d.right_messages[frame.index]))
    throw std::invalid_argument(fmt::format("frame {} has no image of camera {} in {}", frame.index, camera, name()));
  const rosbag::MessageInstance& m = camera == 0 ? d.left_messages[frame.index] : *d.right_messages[frame.index];
  cv::Mat image;
  try {
    if (d.compressed[camera]) {
      boost::shared_ptr<sensor_msgs::CompressedImage> msg;
      {
        std::lock_guard lock(d.read_mutex);
        msg = m.instantiate<sensor_msgs::CompressedImage>();
      }
      image = cv::imdecode(msg->data, cv::IMREAD_UNCHANGED);
    } else {
      boost::shared_ptr<sensor_msgs::Image> msg;
      {
        std::lock_guard lock(d.read_mutex);
        msg = m.instantiate<sensor_msgs::Image>();
      }
      image = bag_detail::greyImage(*msg);
    }
  } catch (const std::exception& e) {
    LoadedImage out;
    out.fault = ImageFault::kUndecodable;
    out.message = fmt::format("cannot read the image message: {}", e.what());
    return out;
  }
  return checkGreyImage(std::move(image), calibration, "the calibration");
}

}  // namespace supervins

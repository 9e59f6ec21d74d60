// `supervins_node`: the pipeline as a ROS 1 node (issue 16). Subscribes to the config's
// imu_topic / image0_topic / image1_topic, runs LiveOdometry (any front end, loop closure on or
// off) and publishes what VINS-Fusion publishes, under its names (docs/ros.md):
//   vins_estimator/odometry      nav_msgs/Odometry   T_world_body at each estimated frame
//   vins_estimator/path          nav_msgs/Path       the VIO trajectory (at most every path_interval s)
//   vins_estimator/point_cloud   sensor_msgs/PointCloud2  the window's landmarks (world)
//   vins_estimator/image_track   sensor_msgs/Image   the left image with the tracked features
//   loop_fusion/odometry_rect    nav_msgs/Odometry   the loop-corrected pose (loop closure on)
//   loop_fusion/pose_graph_path  nav_msgs/Path       the loop-corrected trajectory (loop closure on)
//   tf                           world -> body, body -> cam0 (and cam1)
// Input is bounded (LiveOdometry): a frame the node has no time for is dropped and counted, the
// IMU is never held back. On shutdown it prints the counts and writes ~output_tum (and
// ~output_loop_tum, ~stats) when asked. ~calibration (an EuRoC folder, or a bag `supervins
// convert` wrote) fills what the config leaves out, as a run's dataset does.
//
// C++17: ROS 1's message headers need it; the pipeline is reached through live_odometry.h.

#include <sys/resource.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>

#include <fmt/format.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <spdlog/spdlog.h>
#include <tf2_ros/transform_broadcaster.h>

#include "supervins/bag/bag_dataset.h"
#include "supervins/bag/ros_messages.h"
#include "supervins/config/vins_config.h"
#include "supervins/io/euroc_sensor_yaml.h"
#include "supervins/io/trajectory_io.h"
#include "supervins/pipeline/live_odometry.h"

namespace supervins {
namespace {

using bag_detail::fromRosTime;
using bag_detail::toRosTime;

struct NodeSettings {
  std::string config;
  std::string frontend = "klt";
  bool loop_closure = false;
  std::string vocabulary;
  std::string loop_extractor = "superpoint";
  std::string loop_weights;
  std::string loop_describe = "frontend";
  loop::KeyframeThinningConfig loop_thinning = LiveOdometryOptions{}.loop_thinning;
  int frame_queue = 2;
  std::string world_frame = "world";
  std::string body_frame = "body";
  bool publish_tf = true;
  double path_interval = 0.5;
  double stats_interval = 5.0;
  std::string output_tum;
  std::string output_loop_tum;
  std::string stats;
  std::string calibration;
  bool unlimited_solve_time = false;
};

NodeSettings readSettings(const ros::NodeHandle& p) {
  NodeSettings s;
  if (!p.getParam("config", s.config))
    throw std::runtime_error(
        fmt::format("parameter {}/config (a VINS-Fusion / SuperVINS config file) is required", p.getNamespace()));
  p.param("frontend", s.frontend, s.frontend);
  p.param("loop_closure", s.loop_closure, s.loop_closure);
  p.param("vocabulary", s.vocabulary, s.vocabulary);
  p.param("loop_extractor", s.loop_extractor, s.loop_extractor);
  p.param("loop_weights", s.loop_weights, s.loop_weights);
  p.param("loop_describe", s.loop_describe, s.loop_describe);
  p.param("loop_min_distance", s.loop_thinning.min_distance_m, s.loop_thinning.min_distance_m);
  p.param("loop_min_angle", s.loop_thinning.min_angle_deg, s.loop_thinning.min_angle_deg);
  p.param("loop_min_interval", s.loop_thinning.min_interval_s, s.loop_thinning.min_interval_s);
  p.param("frame_queue", s.frame_queue, s.frame_queue);
  p.param("world_frame", s.world_frame, s.world_frame);
  p.param("body_frame", s.body_frame, s.body_frame);
  p.param("publish_tf", s.publish_tf, s.publish_tf);
  p.param("path_interval", s.path_interval, s.path_interval);
  p.param("stats_interval", s.stats_interval, s.stats_interval);
  p.param("output_tum", s.output_tum, s.output_tum);
  p.param("output_loop_tum", s.output_loop_tum, s.output_loop_tum);
  p.param("stats", s.stats, s.stats);
  p.param("unlimited_solve_time", s.unlimited_solve_time, s.unlimited_solve_time);
  p.param("calibration", s.calibration, s.calibration);
  if (s.frame_queue < 1) throw std::runtime_error("parameter frame_queue must be at least 1");
  if (s.loop_describe != "frontend" && s.loop_describe != "extractor")
    throw std::runtime_error(fmt::format("parameter loop_describe must be frontend or extractor, not '{}'", s.loop_describe));
  try {
    s.loop_thinning.validate();
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("parameters loop_min_distance / loop_min_angle / loop_min_interval: {}", e.what()));
  }
  return s;
}

geometry_msgs::Pose poseMessage(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  geometry_msgs::Pose m;
  m.position.x = p.x();
  m.position.y = p.y();
  m.position.z = p.z();
  m.orientation.w = q.w();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  return m;
}

geometry_msgs::TransformStamped transformMessage(const ros::Time& stamp, const std::string& parent,
                                                 const std::string& child, const Eigen::Isometry3d& T) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = stamp;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  const Eigen::Quaterniond q(T.linear());
  m.transform.translation.x = T.translation().x();
  m.transform.translation.y = T.translation().y();
  m.transform.translation.z = T.translation().z();
  m.transform.rotation.w = q.w();
  m.transform.rotation.x = q.x();
  m.transform.rotation.y = q.y();
  m.transform.rotation.z = q.z();
  return m;
}

/// The calibration the config may leave out (as a run takes it from its dataset): an EuRoC/ASL
/// folder's sensor.yaml files, or what a bag written by `supervins convert` carries.
DatasetCalibration readCalibration(const std::string& path) {
  DatasetCalibration c;
  c.source = path;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const fs::path mav0 = fs::is_directory(fs::path(path) / "mav0", ec) ? fs::path(path) / "mav0" : fs::path(path);
    c.cam0 = readCameraSensorYaml(mav0 / "cam0" / "sensor.yaml");
    if (fs::is_regular_file(mav0 / "cam1" / "sensor.yaml", ec))
      c.cam1 = readCameraSensorYaml(mav0 / "cam1" / "sensor.yaml");
    if (fs::is_regular_file(mav0 / "imu0" / "sensor.yaml", ec))
      c.imu = readImuSensorYaml(mav0 / "imu0" / "sensor.yaml");
    return c;
  }
  BagDatasetOptions options;
  options.require_imu = false;
  options.progress_interval_s = 0.0;
  const BagDataset bag(path, options);
  if (!bag.shipsCalibration())
    throw std::runtime_error(
        fmt::format("{}: the bag carries no calibration (only bags written by `supervins "
                    "convert` do)",
                    path));
  c.cam0 = bag.cam0();
  c.cam1 = bag.cam1();
  c.imu = bag.imuCalibration();
  return c;
}

VinsConfig readNodeConfig(const NodeSettings& s) {
  VinsConfigOptions options;
  if (!s.calibration.empty()) options.dataset = readCalibration(s.calibration);
  return readVinsConfig(s.config, options);
}

long peakResidentKilobytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

class SupervinsNode {
 public:
  SupervinsNode(ros::NodeHandle& nh, ros::NodeHandle& private_nh)
      : settings_(readSettings(private_nh)), config_(readNodeConfig(settings_)) {
    for (const auto& warning : config_.warnings) ROS_WARN("%s", warning.c_str());
    ros::NodeHandle vins(nh, "vins_estimator");
    ros::NodeHandle loop(nh, "loop_fusion");
    odometry_pub_ = vins.advertise<nav_msgs::Odometry>("odometry", 100);
    path_pub_ = vins.advertise<nav_msgs::Path>("path", 10);
    cloud_pub_ = vins.advertise<sensor_msgs::PointCloud2>("point_cloud", 10);
    track_pub_ = vins.advertise<sensor_msgs::Image>("image_track", 2);
    if (settings_.loop_closure) {
      loop_odometry_pub_ = loop.advertise<nav_msgs::Odometry>("odometry_rect", 100);
      loop_path_pub_ = loop.advertise<nav_msgs::Path>("pose_graph_path", 10);
    }
    path_.header.frame_id = settings_.world_frame;
    loop_path_.header.frame_id = settings_.world_frame;

    LiveOdometryOptions options;
    options.frontend = settings_.frontend;
    options.frame_queue_capacity = static_cast<std::size_t>(settings_.frame_queue);
    options.loop_closure = settings_.loop_closure;
    options.loop_vocabulary = settings_.vocabulary;
    options.loop_extractor = settings_.loop_extractor;
    options.loop_weights = settings_.loop_weights;
    options.loop_frontend_features = settings_.loop_describe == "frontend";
    options.loop_thinning = settings_.loop_thinning;
    options.unlimited_solve_time = settings_.unlimited_solve_time;
    odometry_ = std::make_unique<LiveOdometry>(
        config_, options, [this](const LiveEstimate& e) { publishEstimate(e); },
        [this](TimestampNs t, const cv::Mat& image) { publishTrack(t, image); });

    // Bounded subscriber queues: roscpp drops the oldest message of a full queue. The IMU's holds
    // 2 s at 400 Hz, the images' a few frames (LiveOdometry bounds what waits beyond them).
    const VinsTopics& topics = config_.topics;
    imu_sub_ = nh.subscribe(topics.imu, 800, &SupervinsNode::onImu, this, ros::TransportHints().tcpNoDelay());
    image0_sub_ = nh.subscribe<sensor_msgs::Image>(topics.image0, 5,
                                                   [this](const sensor_msgs::ImageConstPtr& m) { onImage(0, m); });
    if (odometry_->isStereo())
      image1_sub_ = nh.subscribe<sensor_msgs::Image>(topics.image1, 5,
                                                     [this](const sensor_msgs::ImageConstPtr& m) { onImage(1, m); });
    ROS_INFO("supervins_node: %s, %s + IMU, %s front end%s; %s, %s%s%s", settings_.config.c_str(),
             odometry_->isStereo() ? "stereo" : "mono", settings_.frontend.c_str(),
             settings_.loop_closure ? ", loop closure" : "", topics.imu.c_str(), topics.image0.c_str(),
             odometry_->isStereo() ? ", " : "", odometry_->isStereo() ? topics.image1.c_str() : "");
    watchdog_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { watch(); });
  }

  /// After ros::spin returns: processes what is queued, writes the outputs, says what happened.
  int finish() {
    int status = 0;
    try {
      odometry_->finish();
    } catch (const std::exception& e) {
      ROS_ERROR("supervins_node: %s", e.what());
      status = 1;
    }
    const LiveCounts c = odometry_->counts();
    const std::string summary = fmt::format(
        "supervins_node: {} IMU samples ({} out of order, {} overflowed), {} + {} images ({} unpaired, {} bad, {} out "
        "of order), {} frames queued, {} dropped (behind), {} processed, {} estimated; at most {} frames waiting; "
        "peak memory {:.1f} MB",
        c.imu_received, c.imu_out_of_order, c.imu_overflow, c.images_received[0], c.images_received[1],
        c.images_unpaired, c.images_bad, c.images_out_of_order, c.frames_queued, c.frames_dropped, c.frames_processed,
        c.frames_estimated, c.max_frames_waiting, static_cast<double>(peakResidentKilobytes()) / 1024.0);
    std::printf("%s\n", summary.c_str());
    std::fflush(stdout);
    try {
      if (!settings_.output_tum.empty()) {
        writeTum(settings_.output_tum, odometry_->trajectory());
        std::printf("supervins_node: wrote %s\n", settings_.output_tum.c_str());
      }
      if (!settings_.output_loop_tum.empty()) {
        writeTum(settings_.output_loop_tum, odometry_->loopCorrectedTrajectory());
        std::printf("supervins_node: wrote %s\n", settings_.output_loop_tum.c_str());
      }
      if (!settings_.stats.empty()) writeStats(c);
    } catch (const std::exception& e) {
      ROS_ERROR("supervins_node: %s", e.what());
      status = 1;
    }
    return status;
  }

 private:
  void onImu(const sensor_msgs::ImuConstPtr& m) {
    ImuSample s;
    s.t = fromRosTime(m->header.stamp);
    s.gyro = {m->angular_velocity.x, m->angular_velocity.y, m->angular_velocity.z};
    s.accel = {m->linear_acceleration.x, m->linear_acceleration.y, m->linear_acceleration.z};
    odometry_->addImu(s);
  }

  void onImage(int camera, const sensor_msgs::ImageConstPtr& m) {
    cv::Mat grey;
    try {
      grey = bag_detail::greyImage(*m);
    } catch (const std::exception& e) {
      ROS_WARN_THROTTLE(5.0, "supervins_node: image on %s skipped: %s",
                        (camera == 0 ? config_.topics.image0 : config_.topics.image1).c_str(), e.what());
      return;
    }
    odometry_->addImage(camera, fromRosTime(m->header.stamp), std::move(grey));
  }

  void publishEstimate(const LiveEstimate& e) {
    const EstimatorUpdate& u = e.update;
    if (!u.has_pose) return;
    const ros::Time stamp = toRosTime(u.t);
    const StampedPose& pose = u.T_world_body;
    nav_msgs::Odometry odometry;
    odometry.header.stamp = stamp;
    odometry.header.frame_id = settings_.world_frame;
    odometry.child_frame_id = settings_.body_frame;
    odometry.pose.pose = poseMessage(pose.p, pose.q);
    // REP 105: the twist is in the child (body) frame.
    const Eigen::Vector3d v_body = pose.q.conjugate() * u.velocity;
    odometry.twist.twist.linear.x = v_body.x();
    odometry.twist.twist.linear.y = v_body.y();
    odometry.twist.twist.linear.z = v_body.z();
    odometry_pub_.publish(odometry);

    geometry_msgs::PoseStamped stamped;
    stamped.header = odometry.header;
    stamped.pose = odometry.pose.pose;
    const bool path_due = (stamp - last_path_).toSec() >= settings_.path_interval;
    path_.poses.push_back(stamped);
    if (path_due && path_pub_.getNumSubscribers() > 0) {
      path_.header.stamp = stamp;
      path_pub_.publish(path_);
    }

    if (settings_.publish_tf) {
      const Eigen::Isometry3d T_world_body = pose.isometry();
      tf_.sendTransform(transformMessage(stamp, settings_.world_frame, settings_.body_frame, T_world_body));
      tf_.sendTransform(transformMessage(stamp, settings_.body_frame, "cam0", u.T_body_cam0));
      if (odometry_->isStereo())
        tf_.sendTransform(transformMessage(stamp, settings_.body_frame, "cam1", config_.estimator.T_body_cam[1]));
    }

    if (cloud_pub_.getNumSubscribers() > 0) {
      sensor_msgs::PointCloud2 cloud;
      cloud.header.stamp = stamp;
      cloud.header.frame_id = settings_.world_frame;
      sensor_msgs::PointCloud2Modifier modifier(cloud);
      modifier.setPointCloud2FieldsByString(1, "xyz");
      modifier.resize(e.landmarks.size());
      sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
      for (const Eigen::Vector3d& p : e.landmarks) {
        *x = static_cast<float>(p.x());
        *y = static_cast<float>(p.y());
        *z = static_cast<float>(p.z());
        ++x;
        ++y;
        ++z;
      }
      cloud_pub_.publish(cloud);
    }

    if (e.loop_corrected) {
      nav_msgs::Odometry rect = odometry;
      rect.pose.pose = poseMessage(e.loop_corrected->p, e.loop_corrected->q);
      loop_odometry_pub_.publish(rect);
      geometry_msgs::PoseStamped corrected;
      corrected.header = odometry.header;
      corrected.pose = rect.pose.pose;
      loop_path_.poses.push_back(corrected);
      if (path_due && loop_path_pub_.getNumSubscribers() > 0) {
        loop_path_.header.stamp = stamp;
        loop_path_pub_.publish(loop_path_);
      }
    }
    if (path_due) last_path_ = stamp;
  }

  void publishTrack(TimestampNs t, const cv::Mat& bgr) {
    if (track_pub_.getNumSubscribers() == 0) return;
    sensor_msgs::Image m;
    m.header.stamp = toRosTime(t);
    m.header.frame_id = "cam0";
    m.height = static_cast<std::uint32_t>(bgr.rows);
    m.width = static_cast<std::uint32_t>(bgr.cols);
    m.encoding = "bgr8";
    m.step = static_cast<std::uint32_t>(bgr.cols * 3);
    m.data.assign(bgr.datastart, bgr.dataend);
    track_pub_.publish(m);
  }

  void watch() {
    if (odometry_->failed()) {
      ROS_ERROR("supervins_node: the pipeline stopped on an error; shutting down");
      ros::shutdown();
      return;
    }
    if (settings_.stats_interval <= 0.0) return;
    const auto now = ros::WallTime::now();
    if ((now - last_stats_).toSec() < settings_.stats_interval) return;
    last_stats_ = now;
    const LiveCounts c = odometry_->counts();
    const std::size_t dropped = c.frames_dropped - dropped_at_last_stats_;
    dropped_at_last_stats_ = c.frames_dropped;
    if (dropped > 0) {
      ROS_WARN(
          "supervins_node: %zu frames dropped in the last %.0f s (the node is behind); %zu processed, %zu "
          "dropped in all",
          dropped, settings_.stats_interval, c.frames_processed, c.frames_dropped);
    } else {
      ROS_INFO("supervins_node: %zu frames processed, %zu estimated, %zu dropped in all", c.frames_processed,
               c.frames_estimated, c.frames_dropped);
    }
  }

  void writeStats(const LiveCounts& c) const {
    std::ofstream out(settings_.stats);
    out << fmt::format(
        "{{\"imu_received\": {}, \"imu_out_of_order\": {}, \"imu_overflow\": {}, \"images_received\": [{}, {}], "
        "\"images_unpaired\": {}, \"images_bad\": {}, \"frames_queued\": {}, \"frames_dropped\": {}, "
        "\"frames_processed\": {}, \"frames_estimated\": {}, \"max_frames_waiting\": {}, \"peak_rss_mb\": {:.1f}}}\n",
        c.imu_received, c.imu_out_of_order, c.imu_overflow, c.images_received[0], c.images_received[1],
        c.images_unpaired, c.images_bad, c.frames_queued, c.frames_dropped, c.frames_processed, c.frames_estimated,
        c.max_frames_waiting, static_cast<double>(peakResidentKilobytes()) / 1024.0);
  }

  NodeSettings settings_;
  VinsConfig config_;
  ros::Publisher odometry_pub_, path_pub_, cloud_pub_, track_pub_, loop_odometry_pub_, loop_path_pub_;
  ros::Subscriber imu_sub_, image0_sub_, image1_sub_;
  ros::WallTimer watchdog_;
  tf2_ros::TransformBroadcaster tf_;
  // Touched by the worker thread only (publishEstimate).
  nav_msgs::Path path_;
  nav_msgs::Path loop_path_;
  ros::Time last_path_;
  // Touched by the timer only.
  ros::WallTime last_stats_ = ros::WallTime::now();
  std::size_t dropped_at_last_stats_ = 0;
  // Last: destroyed first, so that its worker (which publishes) stops before the publishers go.
  std::unique_ptr<LiveOdometry> odometry_;
};

}  // namespace
}  // namespace supervins

int main(int argc, char** argv) {
  ros::init(argc, argv, "supervins");
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  spdlog::set_pattern("[%l] %v");
  try {
    supervins::SupervinsNode node(nh, private_nh);
    ros::spin();
    return node.finish();
  } catch (const std::exception& e) {
    ROS_FATAL("supervins_node: %s", e.what());
    std::fprintf(stderr, "supervins_node: error: %s\n", e.what());
    return 1;
  }
}

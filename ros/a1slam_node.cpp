// a1slam_node — the SLAM pipeline on live ROS1 topics. The same Pipeline object as
// `a1slam run`: scans in, the pose out at sensor rate, the trajectory and the map at lower
// rates, tf following REP 105.
//
// Subscribes: ~scan_topic (sensor_msgs/LaserScan, default /slamware_ros_sdk_server_node/scan),
//   ~imu_topic (sensor_msgs/Imu, when motion/use_imu), ~odom_topic (nav_msgs/Odometry, when
//   motion/use_odometry).
// Publishes: /pose_estimate (PoseStamped, every scan), /pose_cov_estimate
//   (PoseWithCovarianceStamped), /registered_scan (PointCloud2, map frame), /traj_estimate
//   (Path, ~traj_rate Hz), /map (OccupancyGrid, latched, ~map_rate Hz), both also as soon as a
//   loop closure's solve has moved the poses, tf map → odom (with odometry) or map → base_link.
// Services: ~save (std_srvs/Trigger): writes trajectory, graph, stats, map, report and session
//   into ~output_dir (and the session to ~session_file when set). SIGINT saves the same before
//   exiting. ~save_session (std_srvs/Trigger): the session alone, as it is now, to
//   ~session_file (default ~output_dir/session.a1s), for `a1slam localize --session`.
// Parameters: every setting of config/default.yaml under the same name, '.' as '/'
//   (~gicp/max_correspondence_distance), and ~config_file to load a YAML first.
//
// ~mode:=localization localizes in a saved map instead, which stays as it is: ~session_file
// (a session, its settings under the parameters) or ~map_file (a map_server YAML). The same
// pose topics and tf; /map published once (latched); /initialpose
// (PoseWithCovarianceStamped, RViz's "2D Pose Estimate") places the robot, otherwise the
// whole map is searched for it; ~save writes trajectory.tum, localization.tsv and stats.json.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <deque>
#include <type_traits>

#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/map_files.hpp"
#include "a1slam/io/run_outputs.hpp"
#include "a1slam/io/session.hpp"
#include "a1slam/localizer.hpp"
#include "a1slam/pipeline.hpp"
#include "ros_geometry.hpp"

namespace {

using namespace a1slam;

volatile std::sig_atomic_t stop_requested = 0;

using ros_geometry::quaternion_of;
using ros_geometry::yaw_of;

geometry_msgs::Pose pose_of(const SE2& p) {
  geometry_msgs::Pose out;
  out.position.x = p.x();
  out.position.y = p.y();
  out.orientation = quaternion_of(p.theta());
  return out;
}

// A value under a '/'-separated path in the private namespace's parameter tree, if set.
const XmlRpc::XmlRpcValue* find_param(const XmlRpc::XmlRpcValue& tree, const std::string& path) {
  const XmlRpc::XmlRpcValue* node = &tree;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    const std::string key = path.substr(start, end - start);
    if (node->getType() != XmlRpc::XmlRpcValue::TypeStruct || !node->hasMember(key)) return nullptr;
    node = &(*const_cast<XmlRpc::XmlRpcValue*>(node))[key];
    start = end + 1;
  }
  return node;
}

// The same settings as the YAML config, from the private namespace, '.' written as '/', on top
// of `config` (the defaults, or a saved session's). The
// whole namespace is fetched in one call: one master round trip per field made start-up take
// seconds on a loaded machine.
SlamConfig load_config(const ros::NodeHandle& pnh, SlamConfig config = {}) {
  std::string file;
  if (pnh.getParam("config_file", file) && !file.empty()) io::load_config(file, &config);
  XmlRpc::XmlRpcValue tree;
  if (!pnh.getParam(pnh.getNamespace(), tree)) return (config.validate(), config);
  visit_fields(config, [&](std::string_view name, auto& field, std::string_view) {
    std::string key(name);
    std::replace(key.begin(), key.end(), '.', '/');
    const XmlRpc::XmlRpcValue* value = find_param(tree, key);
    if (value == nullptr) return;
    auto& v = *const_cast<XmlRpc::XmlRpcValue*>(value);
    using T = std::decay_t<decltype(field)>;
    const auto type = v.getType();
    const auto wrong = [&] {
      throw std::invalid_argument("parameter ~" + key + " has the wrong type");
    };
    if constexpr (std::is_same_v<T, double>) {
      if (type == XmlRpc::XmlRpcValue::TypeDouble)
        field = static_cast<double>(v);
      else if (type == XmlRpc::XmlRpcValue::TypeInt)
        field = static_cast<int>(v);
      else
        wrong();
    } else if constexpr (std::is_same_v<T, bool>) {
      if (type != XmlRpc::XmlRpcValue::TypeBoolean) wrong();
      field = static_cast<bool>(v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (type != XmlRpc::XmlRpcValue::TypeString) wrong();
      field = static_cast<std::string>(v);
    } else if constexpr (std::is_enum_v<T>) {
      if (type != XmlRpc::XmlRpcValue::TypeString) wrong();
      parse_setting(static_cast<std::string>(v), &field);
    } else {
      if (type != XmlRpc::XmlRpcValue::TypeInt || static_cast<int>(v) < 0) wrong();
      field = static_cast<T>(static_cast<int>(v));
    }
  });
  config.validate();
  return config;
}

// What both modes share: the frames, the pose, cloud and map topics, tf, and the odometry.
class NodeBase {
 protected:
  NodeBase(ros::NodeHandle& nh, ros::NodeHandle& pnh, const SlamConfig& config)
      : pnh_(pnh), tf_listener_(tf_buffer_) {
    pnh.param<std::string>("scan_topic", scan_topic_, "/slamware_ros_sdk_server_node/scan");
    pnh.param<std::string>("imu_topic", imu_topic_, "/imu");
    pnh.param<std::string>("odom_topic", odom_topic_, "/odom");
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param<std::string>("output_dir", output_dir_, "a1slam_output");
    pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("pose_estimate", 10);
    pose_cov_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose_cov_estimate", 10);
    map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("registered_scan", 5);
    if (config.motion.use_odometry)
      odom_sub_ = nh.subscribe(odom_topic_, 2000, &NodeBase::on_odometry, this);
  }

  std::string input() const { return "ROS topic " + scan_topic_; }

  static Scan scan_of(const sensor_msgs::LaserScan& msg) {
    const ScanMetadata meta{msg.angle_min, msg.angle_increment, msg.range_min,
                            msg.range_max, msg.scan_time,       msg.time_increment};
    return Scan::uniform(msg.header.stamp.toSec(), meta,
                         std::vector<double>(msg.ranges.begin(), msg.ranges.end()));
  }

  // Odometry interpolated at t, or the latest before it.
  std::optional<SE2> odometry_at(double t) const {
    if (odometry_.empty()) return std::nullopt;
    for (std::size_t i = odometry_.size() - 1; i > 0; --i) {
      if (odometry_[i - 1].first <= t && t <= odometry_[i].first) {
        const double span = odometry_[i].first - odometry_[i - 1].first;
        return SE2::interpolate(odometry_[i - 1].second, odometry_[i].second,
                                span > 0 ? (t - odometry_[i - 1].first) / span : 0.0);
      }
    }
    return odometry_.back().first <= t ? std::optional<SE2>(odometry_.back().second) : std::nullopt;
  }

  // T_laser_base from tf (the static mount), identity when the scan is in the base frame or no
  // transform is known yet. Never waits: under sim time a timeout would not pass once the
  // clock stops.
  SE2 laser_to_base(const std::string& laser_frame) {
    if (laser_frame.empty() || laser_frame == base_frame_) return SE2();
    if (!laser_to_base_) {
      if (!tf_buffer_.canTransform(laser_frame, base_frame_, ros::Time(0))) {
        ROS_WARN_ONCE("a1slam: no tf %s -> %s yet: taking the laser as mounted at the base",
                      base_frame_.c_str(), laser_frame.c_str());
        return SE2();
      }
      const auto t = tf_buffer_.lookupTransform(laser_frame, base_frame_, ros::Time(0));
      laser_to_base_ =
          SE2(t.transform.translation.x, t.transform.translation.y, yaw_of(t.transform.rotation));
    }
    return *laser_to_base_;
  }

  // A scan's pose published: the base's pose and covariance, tf, and the scan's points (none:
  // no cloud).
  void publish_scan_pose(const sensor_msgs::LaserScan& msg, const SE2& T_map_scan,
                         const Eigen::Matrix3d& covariance, const std::optional<SE2>& odometry,
                         const std::vector<Eigen::Vector2d>& points) {
    const SE2 T_map_base = T_map_scan * laser_to_base(msg.header.frame_id);
    publish_pose(msg.header.stamp, T_map_base, covariance);
    publish_tf(msg.header.stamp, T_map_base, odometry);
    publish_cloud(msg.header.stamp, T_map_scan, points);
  }

  void publish_grid(const OccupancyImage& grid, double stamp) {
    nav_msgs::OccupancyGrid msg;
    msg.header.stamp = ros::Time(stamp);
    msg.header.frame_id = map_frame_;
    msg.info.map_load_time = msg.header.stamp;
    msg.info.resolution = static_cast<float>(grid.resolution);
    msg.info.width = static_cast<std::uint32_t>(grid.width);
    msg.info.height = static_cast<std::uint32_t>(grid.height);
    msg.info.origin.position.x = grid.origin.x();
    msg.info.origin.position.y = grid.origin.y();
    msg.info.origin.orientation.w = 1.0;
    msg.data.reserve(grid.cells.size());
    for (const OccupancyGrid::Cell cell : grid.cells) {
      msg.data.push_back(cell == OccupancyGrid::Cell::unknown    ? -1
                         : cell == OccupancyGrid::Cell::occupied ? 100
                                                                 : 0);
    }
    map_pub_.publish(msg);
  }

  // A Trigger service's answer: what `saving` said (success when `saved` after it), or the
  // error it threw.
  template <class Saving, class Saved>
  static bool answer(Saving saving, Saved saved, std_srvs::Trigger::Response* response) {
    try {
      response->message = saving();
      response->success = saved();
    } catch (const std::exception& e) {
      response->success = false;
      response->message = e.what();
    }
    return true;
  }

  ros::NodeHandle pnh_;
  std::string scan_topic_, imu_topic_, odom_topic_, map_frame_, odom_frame_, base_frame_,
      output_dir_;
  tf2_ros::Buffer tf_buffer_;

 private:
  void on_odometry(const nav_msgs::Odometry::ConstPtr& msg) {
    odometry_.emplace_back(msg->header.stamp.toSec(),
                           SE2(msg->pose.pose.position.x, msg->pose.pose.position.y,
                               yaw_of(msg->pose.pose.orientation)));
    while (odometry_.size() > 1000) odometry_.pop_front();
  }

  void publish_pose(const ros::Time& stamp, const SE2& pose, const Eigen::Matrix3d& covariance) {
    geometry_msgs::PoseStamped p;
    p.header.stamp = stamp;
    p.header.frame_id = map_frame_;
    p.pose = pose_of(pose);
    pose_pub_.publish(p);
    geometry_msgs::PoseWithCovarianceStamped c;
    c.header = p.header;
    c.pose.pose = p.pose;
    const int index[3] = {0, 1, 5};  // x, y, yaw in the 6×6 (x, y, z, roll, pitch, yaw)
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j)
        c.pose.covariance[static_cast<std::size_t>(6 * index[i] + index[j])] = covariance(i, j);
    }
    pose_cov_pub_.publish(c);
  }

  void publish_tf(const ros::Time& stamp, const SE2& T_map_base,
                  const std::optional<SE2>& T_odom_base) {
    geometry_msgs::TransformStamped t;
    t.header.stamp = stamp;
    t.header.frame_id = map_frame_;
    // REP 105: with odometry, publish map → odom so that map → odom → base_link is our pose.
    const SE2 T = T_odom_base ? T_map_base * T_odom_base->inverse() : T_map_base;
    t.child_frame_id = T_odom_base ? odom_frame_ : base_frame_;
    t.transform.translation.x = T.x();
    t.transform.translation.y = T.y();
    t.transform.rotation = quaternion_of(T.theta());
    tf_broadcaster_.sendTransform(t);
  }

  void publish_cloud(const ros::Time& stamp, const SE2& T_map_scan,
                     const std::vector<Eigen::Vector2d>& points) {
    if (cloud_pub_.getNumSubscribers() == 0 || points.empty()) return;
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = stamp;
    cloud.header.frame_id = map_frame_;
    sensor_msgs::PointCloud2Modifier modifier(cloud);
    modifier.setPointCloud2FieldsByString(1, "xyz");
    modifier.resize(points.size());
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    for (const auto& p : points) {
      const Eigen::Vector2d w = T_map_scan * p;
      *x = static_cast<float>(w.x()), *y = static_cast<float>(w.y()), *z = 0.0f;
      ++x, ++y, ++z;
    }
    cloud_pub_.publish(cloud);
  }

  std::deque<std::pair<double, SE2>> odometry_;
  std::optional<SE2> laser_to_base_;
  ros::Publisher pose_pub_, pose_cov_pub_, map_pub_, cloud_pub_;
  ros::Subscriber odom_sub_;
  tf2_ros::TransformListener tf_listener_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
};

// Mapping: the pipeline, its trajectory and its growing map.
class SlamNode : NodeBase {
 public:
  SlamNode(ros::NodeHandle& nh, ros::NodeHandle& pnh, const SlamConfig& config)
      : NodeBase(nh, pnh, config), config_(config), pipeline_(config_), map_builder_(config_.map) {
    pnh.param("traj_rate", traj_rate_, 1.0);
    pnh.param("map_rate", map_rate_, 1.0);
    traj_pub_ = nh.advertise<nav_msgs::Path>("traj_estimate", 1);
    scan_sub_ = nh.subscribe(scan_topic_, 200, &SlamNode::on_scan, this);
    if (config_.motion.use_imu) imu_sub_ = nh.subscribe(imu_topic_, 2000, &SlamNode::on_imu, this);
    save_srv_ = pnh.advertiseService("save", &SlamNode::on_save, this);
    save_session_srv_ = pnh.advertiseService("save_session", &SlamNode::on_save_session, this);
    traj_timer_ = nh.createTimer(ros::Duration(1.0 / std::max(traj_rate_, 0.01)),
                                 [this](const ros::TimerEvent&) { publish_trajectory(); });
    map_timer_ = nh.createTimer(ros::Duration(1.0 / std::max(map_rate_, 0.01)),
                                [this](const ros::TimerEvent&) { publish_map(); });
    ROS_INFO("a1slam: mapping scans from %s, window %d, %d threads%s%s",
             scan_sub_.getTopic().c_str(), config_.window.size, config_.threads,
             config_.motion.use_imu ? ", gyro" : "",
             config_.motion.use_odometry ? ", odometry" : "");
  }

  /// Writes the run's outputs into ~output_dir after a whole-graph solve.
  std::string save() {
    if (pipeline_.stats().accepted == 0) return "nothing to save yet: no scan processed";
    io::RunInfo info;
    info.input = input();
    info.wall_time = processing_seconds_;
    info.log_duration =
        pipeline_.online_trajectory().end_time() - pipeline_.online_trajectory().start_time();
    std::filesystem::create_directories(output_dir_);
    io::finish_run(output_dir_, pipeline_, map_builder_, io::RunEnd::complete, &info);
    if (!info.map_error.empty()) ROS_WARN("a1slam: no map: %s", info.map_error.c_str());
    std::string session;
    if (pnh_.getParam("session_file", session) && !session.empty())
      io::write_session(session, pipeline_, info.input);
    return "saved " + std::to_string(pipeline_.stats().accepted) + " poses and the map to " +
           output_dir_;
  }

 private:
  /// Writes the session as it is now (no final solve) to ~session_file.
  std::string save_session() {
    if (pipeline_.stats().accepted == 0) return "nothing to save yet: no scan processed";
    std::string file;
    pnh_.param<std::string>("session_file", file, "");
    if (file.empty()) file = output_dir_ + "/" + io::kSessionFile;
    const std::filesystem::path parent = std::filesystem::path(file).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    io::write_session(file, pipeline_, input());
    return "saved the session of " + std::to_string(pipeline_.stats().accepted) + " poses to " +
           file;
  }

  void on_scan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    const auto start = std::chrono::steady_clock::now();
    const Scan scan = scan_of(*msg);
    const std::optional<SE2> odom = odometry_at(scan.timestamp);
    const ScanResult r = pipeline_.add_scan(scan, odom);
    processing_seconds_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!r.accepted) {
      ROS_WARN_THROTTLE(5.0, "a1slam: scan at %.3f skipped: %s", scan.timestamp,
                        r.rejection_detail.c_str());
      return;
    }
    publish_scan_pose(*msg, r.T_world_scan, r.covariance, odom,
                      r.scan ? r.scan->points : std::vector<Eigen::Vector2d>{});
    if (r.corrected) {  // a loop closure moved the past: show it now, not at the next tick
      publish_trajectory();
      publish_map();
    }
  }

  void on_imu(const sensor_msgs::Imu::ConstPtr& msg) {
    pipeline_.add_imu(msg->header.stamp.toSec(), msg->angular_velocity.z);
  }

  void publish_trajectory() {
    const Trajectory t = pipeline_.trajectory();
    if (t.empty()) return;
    nav_msgs::Path path;
    path.header.stamp = ros::Time(t.end_time());
    path.header.frame_id = map_frame_;
    for (const auto& p : t.poses()) {
      geometry_msgs::PoseStamped s;
      s.header.stamp = ros::Time(p.time);
      s.header.frame_id = map_frame_;
      s.pose = pose_of(p.pose);
      path.poses.push_back(s);
    }
    traj_pub_.publish(path);
  }

  void publish_map() {
    if (pipeline_.kept_keyframes().empty()) return;
    map_builder_.submit(pipeline_.map_keyframes());  // drawn on the builder's thread
    const auto grid = map_builder_.latest();
    if (!grid || grid == published_map_ || grid->empty()) return;
    published_map_ = grid;
    publish_grid(io::occupancy_image(*grid), pipeline_.online_trajectory().end_time());
  }

  bool saved() const { return pipeline_.stats().accepted > 0; }
  bool on_save(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
    return answer([this] { return save(); }, [this] { return saved(); }, &response);
  }
  bool on_save_session(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
    return answer([this] { return save_session(); }, [this] { return saved(); }, &response);
  }

  SlamConfig config_;
  Pipeline pipeline_;
  MapBuilder map_builder_;
  std::shared_ptr<const OccupancyGrid> published_map_;
  double traj_rate_ = 1.0, map_rate_ = 1.0, processing_seconds_ = 0.0;
  ros::Publisher traj_pub_;
  ros::Subscriber scan_sub_, imu_sub_;
  ros::ServiceServer save_srv_, save_session_srv_;
  ros::Timer traj_timer_, map_timer_;
};

// The map to localize in, its settings and its picture: a session (~session_file) or a
// map_server map (~map_file).
struct SavedMap {
  std::string name;
  SlamConfig config;
  LocalizationMap map;
  OccupancyImage image;
};

SavedMap load_saved_map(const ros::NodeHandle& pnh) {
  std::string session, map_file;
  pnh.param<std::string>("session_file", session, "");
  pnh.param<std::string>("map_file", map_file, "");
  if (session.empty() == map_file.empty())
    throw std::invalid_argument("~mode localization needs one of ~session_file and ~map_file");
  SavedMap saved;
  if (!session.empty()) {
    const io::SessionMap read = io::read_session_map(session);
    saved.config = load_config(pnh, read.config);
    saved.name = session;
    saved.map = LocalizationMap::from_keyframes(read.keyframes);
    saved.image = io::occupancy_image(build_grid(read.keyframes, saved.config.map));
  } else {
    saved.config = load_config(pnh);
    const io::MapServerMap grid = io::read_map_server(map_file);
    double spacing = 1.0;
    pnh.param("view_spacing", spacing, 1.0);
    saved.name = map_file;
    saved.image = io::occupancy_image(grid);
    saved.map = LocalizationMap::from_grid(saved.image, spacing, saved.config.preprocess.range_max);
  }
  if (saved.map.size() == 0)
    throw std::invalid_argument(saved.name + ": holds nothing to localize in");
  return saved;
}

// Localization in a saved map, which stays as it is.
class LocalizationNode : NodeBase {
 public:
  LocalizationNode(ros::NodeHandle& nh, ros::NodeHandle& pnh, SavedMap saved)
      : NodeBase(nh, pnh, saved.config),
        map_name_(saved.name),
        config_(saved.config),
        localizer_(std::move(saved.map), config_) {
    publish_grid(saved.image, ros::Time::now().toSec());
    scan_sub_ = nh.subscribe(scan_topic_, 200, &LocalizationNode::on_scan, this);
    if (config_.motion.use_imu)
      imu_sub_ = nh.subscribe(imu_topic_, 2000, &LocalizationNode::on_imu, this);
    initial_sub_ = nh.subscribe("initialpose", 5, &LocalizationNode::on_initial_pose, this);
    save_srv_ = pnh.advertiseService("save", &LocalizationNode::on_save, this);
    ROS_INFO("a1slam: localizing scans from %s in %s (%zu keyframes)", scan_sub_.getTopic().c_str(),
             map_name_.c_str(), localizer_.map().size());
  }

  /// trajectory.tum, localization.tsv and stats.json into ~output_dir.
  std::string save() {
    if (results_.empty()) return "nothing to save yet: no scan localized";
    io::LocalizationInfo info;
    info.input = input();
    info.map = map_name_;
    info.log_duration = results_.back().time - results_.front().time;
    info.wall_time = processing_seconds_;
    std::filesystem::create_directories(output_dir_);
    io::write_localization_outputs(output_dir_, localizer_, results_, info, config_);
    return "saved the localization of " + std::to_string(results_.size()) + " scans to " +
           output_dir_;
  }

 private:
  void on_scan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    laser_frame_ = msg->header.frame_id;
    const Scan scan = scan_of(*msg);
    const std::optional<SE2> odom = odometry_at(scan.timestamp);
    const LocalizationResult r = localizer_.add_scan(scan, odom);
    processing_seconds_ += r.seconds;
    results_.push_back(r);
    if (r.status != last_status_) {
      ROS_INFO("a1slam: scan at %.3f %s%s", r.time, to_string(r.status),
               r.status == LocalizationStatus::found ? " by a search of the whole map" : "");
      last_status_ = r.status;
    }
    if (r.status == LocalizationStatus::lost || r.status == LocalizationStatus::skipped) return;
    // The registration's covariance against the map (zero on the motion model alone).
    const Eigen::Matrix3d& information = r.registration.information;
    const Eigen::Matrix3d covariance = r.registration.ok() && information.determinant() > 0.0
                                           ? Eigen::Matrix3d(information.inverse())
                                           : Eigen::Matrix3d::Zero();
    publish_scan_pose(*msg, r.pose, covariance, odom, {});
  }

  void on_imu(const sensor_msgs::Imu::ConstPtr& msg) {
    localizer_.add_imu(msg->header.stamp.toSec(), msg->angular_velocity.z);
  }

  // RViz's "2D Pose Estimate": the base's pose in the map; the next scan is tracked from there.
  void on_initial_pose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg) {
    const SE2 T_map_base(msg->pose.pose.position.x, msg->pose.pose.position.y,
                         yaw_of(msg->pose.pose.orientation));
    localizer_.set_pose(T_map_base * laser_to_base(laser_frame_).inverse());
    ROS_INFO("a1slam: initial pose (%.3f, %.3f, %.1f deg) from %s", T_map_base.x(), T_map_base.y(),
             T_map_base.theta() / kRadPerDeg, initial_sub_.getTopic().c_str());
  }

  bool on_save(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
    return answer([this] { return save(); }, [this] { return !results_.empty(); }, &response);
  }

  std::string map_name_;
  SlamConfig config_;
  Localizer localizer_;
  std::vector<LocalizationResult> results_;
  std::optional<LocalizationStatus> last_status_;
  std::string laser_frame_;
  double processing_seconds_ = 0.0;
  ros::Subscriber scan_sub_, imu_sub_, initial_sub_;
  ros::ServiceServer save_srv_;
};

// Runs a node of either mode until ROS stops or a signal comes, then saves.
template <class Node>
void spin_and_save(Node& node) {
  // One thread for callbacks, in arrival order: scans, gyro and odometry never race.
  while (ros::ok() && stop_requested == 0)
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.02));
  ROS_INFO("a1slam: %s", node.save().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "a1slam", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, [](int) { stop_requested = 1; });
  std::signal(SIGTERM, [](int) { stop_requested = 1; });
  ros::NodeHandle nh, pnh("~");
  try {
    std::string mode;
    pnh.param<std::string>("mode", mode, "mapping");
    if (mode == "mapping") {
      SlamNode node(nh, pnh, load_config(pnh));
      spin_and_save(node);
    } else if (mode == "localization") {
      LocalizationNode node(nh, pnh, load_saved_map(pnh));
      spin_and_save(node);
    } else {
      throw std::invalid_argument("~mode is '" + mode + "': mapping or localization");
    }
  } catch (const std::exception& e) {
    ROS_FATAL("a1slam: %s", e.what());
    ros::shutdown();
    return 1;
  }
  ros::shutdown();
  return 0;
}

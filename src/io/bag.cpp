#include "a1slam/io/bag.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>

#include <cmath>
#include <map>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/bag_structure.hpp"
#include "bag_topics.hpp"
#include "ros_geometry.hpp"

namespace a1slam::io {

namespace {

constexpr const char* kScanType = "sensor_msgs/LaserScan";
constexpr const char* kImuType = "sensor_msgs/Imu";
constexpr const char* kOdomType = "nav_msgs/Odometry";

using ros_geometry::quaternion_of;
using ros_geometry::yaw_of;

ros::Time stamp(double t) { return ros::Time(std::max(t, 0.0)); }

}  // namespace

bool bag_support() { return true; }

struct BagReader::Impl {
  std::string name;
  rosbag::Bag bag;
  BagTopics topics;
  std::unique_ptr<rosbag::View> view;
  rosbag::View::iterator it;
  std::size_t index = 0, scans = 0;
  std::optional<SE2> odometry;
};

BagReader::BagReader(const std::filesystem::path& path, const BagTopics& topics)
    : impl_(std::make_unique<Impl>()) {
  Impl& b = *impl_;
  b.name = path.string();
  check_bag_structure(path);
  try {
    b.bag.open(path.string(), rosbag::bagmode::Read);
    std::map<std::string, std::string> types;
    rosbag::View all(b.bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) types[c->topic] = c->datatype;
    b.topics.scan = choose_topic(types, topics.scan, kScanType, true, b.name);
    b.topics.imu = choose_topic(types, topics.imu, kImuType, false, b.name);
    b.topics.odometry = choose_topic(types, topics.odometry, kOdomType, false, b.name);
    std::vector<std::string> wanted{b.topics.scan};
    if (!b.topics.imu.empty()) wanted.push_back(b.topics.imu);
    if (!b.topics.odometry.empty()) wanted.push_back(b.topics.odometry);
    b.view = std::make_unique<rosbag::View>(b.bag, rosbag::TopicQuery(wanted));
    b.scans = rosbag::View(b.bag, rosbag::TopicQuery(b.topics.scan)).size();
    b.it = b.view->begin();
  } catch (const rosbag::BagException& e) {
    throw InputError(b.name + ": not a readable ROS1 bag: " + e.what());
  }
}

BagReader::~BagReader() = default;

BagTopics BagReader::topics() const { return impl_->topics; }
std::size_t BagReader::scan_count() const { return impl_->scans; }

std::optional<BagRecord> BagReader::next() {
  Impl& b = *impl_;
  try {
    while (b.it != b.view->end()) {
      const rosbag::MessageInstance m = *b.it;
      ++b.it;
      ++b.index;
      if (m.getTopic() == b.topics.odometry) {
        if (const auto odom = m.instantiate<nav_msgs::Odometry>()) {
          b.odometry = SE2(odom->pose.pose.position.x, odom->pose.pose.position.y,
                           yaw_of(odom->pose.pose.orientation));
        }
      } else if (m.getTopic() == b.topics.imu) {
        if (const auto imu = m.instantiate<sensor_msgs::Imu>())
          return BagImu{imu->header.stamp.toSec(), imu->angular_velocity.z};
      } else if (m.getTopic() == b.topics.scan) {
        const auto msg = m.instantiate<sensor_msgs::LaserScan>();
        if (!msg)
          throw InputError(b.name + ": message " + std::to_string(b.index) + " on " +
                           b.topics.scan + " is not a LaserScan");
        ScanMetadata meta;
        meta.angle_min = msg->angle_min;
        meta.angle_increment = msg->angle_increment;
        meta.range_min = msg->range_min;
        meta.range_max = msg->range_max;
        meta.scan_time = msg->scan_time;
        meta.time_increment = msg->time_increment;
        std::vector<double> ranges(msg->ranges.begin(), msg->ranges.end());
        BagScan out{Scan::uniform(msg->header.stamp.toSec(), meta, std::move(ranges)), b.odometry,
                    b.index};
        if (msg->intensities.size() == msg->ranges.size()) {
          out.scan.intensities.assign(msg->intensities.begin(), msg->intensities.end());
        }
        return out;
      }
    }
  } catch (const rosbag::BagException& e) {
    throw InputError(b.name + ": bag read failed at message " + std::to_string(b.index) + ": " +
                     e.what());
  } catch (const ros::Exception& e) {
    throw InputError(b.name + ": bad message " + std::to_string(b.index) + ": " + e.what());
  }
  return std::nullopt;
}

void write_simulation_bag(const std::filesystem::path& path, const sim::SimulatedRun& run,
                          const BagWriteTopics& topics) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path temp = path.string() + ".tmp";
  {
    rosbag::Bag bag;
    try {
      bag.open(temp.string(), rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      throw std::runtime_error(path.string() + ": cannot write bag: " + e.what());
    }
    for (std::size_t k = 0; k < run.scans.size(); ++k) {
      const Scan& s = run.scans[k];
      sensor_msgs::LaserScan msg;
      msg.header.seq = static_cast<std::uint32_t>(k);
      msg.header.stamp = stamp(s.timestamp);
      msg.header.frame_id = topics.frame;
      msg.angle_min = static_cast<float>(s.metadata.angle_min);
      msg.angle_increment = static_cast<float>(s.metadata.angle_increment);
      msg.angle_max = static_cast<float>(
          s.metadata.angle_min + s.metadata.angle_increment * static_cast<double>(s.size() - 1));
      msg.time_increment = static_cast<float>(s.metadata.time_increment);
      msg.scan_time = static_cast<float>(s.metadata.scan_time);
      msg.range_min = static_cast<float>(s.metadata.range_min);
      msg.range_max = static_cast<float>(s.metadata.range_max);
      for (const double r : s.ranges) {
        // A driver reports no return as +inf (REP 117), a dropout as NaN.
        msg.ranges.push_back(r >= s.metadata.range_max ? std::numeric_limits<float>::infinity()
                             : r <= 0.0                ? std::numeric_limits<float>::quiet_NaN()
                                                       : static_cast<float>(r));
      }
      bag.write(topics.scan, stamp(s.timestamp + s.metadata.scan_time), msg);
      geometry_msgs::PoseStamped truth;
      truth.header.stamp = stamp(run.ground_truth[k].time);
      truth.header.frame_id = "map";
      truth.pose.position.x = run.ground_truth[k].pose.x();
      truth.pose.position.y = run.ground_truth[k].pose.y();
      truth.pose.orientation = quaternion_of(run.ground_truth[k].pose.theta());
      bag.write(topics.ground_truth, truth.header.stamp, truth);
      nav_msgs::Odometry odom;
      odom.header.stamp = stamp(run.odometry[k].time);
      odom.header.frame_id = "odom";
      odom.child_frame_id = "base_link";
      odom.pose.pose.position.x = run.odometry[k].pose.x();
      odom.pose.pose.position.y = run.odometry[k].pose.y();
      odom.pose.pose.orientation = quaternion_of(run.odometry[k].pose.theta());
      bag.write(topics.odometry, odom.header.stamp, odom);
    }
    for (const auto& sample : run.imu) {
      sensor_msgs::Imu imu;
      imu.header.stamp = stamp(sample.time);
      imu.header.frame_id = "imu";
      imu.angular_velocity.z = sample.yaw_rate;
      imu.orientation_covariance[0] = -1.0;  // no orientation estimate
      bag.write(topics.imu, imu.header.stamp, imu);
    }
    bag.close();
  }
  std::filesystem::rename(temp, path);
}

}  // namespace a1slam::io

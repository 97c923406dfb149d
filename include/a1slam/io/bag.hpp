// io/bag.hpp — ROS1 bags without ROS types in the interface: sensor_msgs/LaserScan,
// sensor_msgs/Imu and nav_msgs/Odometry in; the simulator's runs out. Built only with ROS
// (A1SLAM_WITH_ROS); without it, opening a bag is a clear InputError.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "a1slam/scan.hpp"
#include "a1slam/se2.hpp"
#include "a1slam/sim/simulator.hpp"

namespace a1slam::io {

struct BagTopics {
  std::string scan;      ///< sensor_msgs/LaserScan; empty: the only LaserScan topic in the bag
  std::string imu;       ///< sensor_msgs/Imu; empty: the only Imu topic, if any
  std::string odometry;  ///< nav_msgs/Odometry; empty: the only Odometry topic, if any
};

struct BagScan {
  Scan scan;
  std::optional<SE2> odometry;  ///< the latest odometry pose at or before the scan's stamp
  std::size_t index = 0;        ///< message number in the bag, for messages
};

struct BagImu {
  double time = 0.0;
  double yaw_rate = 0.0;  ///< angular_velocity.z (rad/s)
};

using BagRecord = std::variant<BagScan, BagImu>;

/// Whether ROS1 bag support was built in.
bool bag_support();

/// Scans, gyro and odometry from a bag of either ROS (this one's BagReader, or
/// io/ros2_bag.hpp's Ros2BagReader).
class BagSource {
 public:
  virtual ~BagSource() = default;
  /// Next scan or gyro sample in bag order.
  virtual std::optional<BagRecord> next() = 0;
  /// The topics in use (scan, imu, odometry; empty when absent).
  virtual BagTopics topics() const = 0;
  virtual std::size_t scan_count() const = 0;
  /// What was read, for the run's summary ("bag: scans on /scan, ...").
  virtual std::string describe() const;
};

class BagReader final : public BagSource {
 public:
  /// Opens a bag and chooses topics; throws InputError naming the bag (not a bag, no
  /// LaserScan topic, a topic of the wrong type, several candidates and none chosen).
  BagReader(const std::filesystem::path& path, const BagTopics& topics);
  ~BagReader() override;
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;
  std::optional<BagRecord> next() override;
  BagTopics topics() const override;
  std::size_t scan_count() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct BagWriteTopics {
  std::string scan = "/slamware_ros_sdk_server_node/scan";
  std::string imu = "/imu";
  std::string odometry = "/odom";
  std::string ground_truth = "/ground_truth";
  std::string frame = "laser";
};

/// Writes a simulated run as a bag: scans (recorded at the end of their sweep, as a driver
/// publishes them), gyro, odometry and ground truth (geometry_msgs/PoseStamped).
void write_simulation_bag(const std::filesystem::path& path, const sim::SimulatedRun& run,
                          const BagWriteTopics& topics = {});

}  // namespace a1slam::io

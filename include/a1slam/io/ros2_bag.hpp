// io/ros2_bag.hpp — ROS 2 bags without ROS 2: a rosbag2 folder (metadata.yaml and its MCAP or
// SQLite3 files, split bags included) or one `.mcap` / `.db3` file. Scans, gyro and odometry
// come out as from a ROS1 bag (io/bag.hpp's BagSource), so the runner uses either alike.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "a1slam/io/bag.hpp"
#include "a1slam/io/ros2_storage.hpp"
#include "a1slam/sim/simulator.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam::io {

/// A folder (rosbag2 keeps a bag in one), an `.mcap` or a `.db3` file.
bool is_ros2_bag(const std::filesystem::path& path);

/// What a bag holds, from its metadata.yaml and its storage files' own records.
struct Ros2BagContents {
  std::string storage;       ///< "mcap" or "sqlite3"
  int metadata_version = 0;  ///< metadata.yaml's version; 0 for a bare storage file
  std::vector<std::filesystem::path> files;
  std::vector<std::string> file_descriptions;  ///< what wrote each file and how
  std::vector<Ros2Topic> topics;  ///< every topic, by name across the files, counts summed
  std::uint64_t messages = 0;
  std::int64_t start_ns = 0, end_ns = 0;  ///< log times of the first and last message
  std::vector<std::string> warnings;      ///< where metadata.yaml and the files disagree
};

/// Throws InputError naming the bag: no metadata.yaml in a folder, a file it lists missing,
/// compressed files, a storage file that does not read.
Ros2BagContents inspect_ros2_bag(const std::filesystem::path& path);

/// The laser's mounting: the transform from `parent` to the scans' frame, as /tf_static gives it.
struct LaserMount {
  std::string parent, laser;
  SE2 pose;  ///< of the laser in `parent`, projected to the plane
};

class Ros2BagReader final : public BagSource {
 public:
  /// Chooses topics as for ROS1 bags (the only one of a type, or the one asked for); a topic
  /// not serialized as CDR is an error naming it.
  Ros2BagReader(const std::filesystem::path& path, const BagTopics& topics);
  ~Ros2BagReader() override;
  std::optional<BagRecord> next() override;
  BagTopics topics() const override { return topics_; }
  std::size_t scan_count() const override { return scans_; }
  std::string describe() const override;
  /// Known once /tf_static has said where the scans' frame is mounted.
  const std::optional<LaserMount>& laser_mount() const { return mount_; }

 private:
  bool open_next_file();
  void read_static_transforms(std::string_view cdr, const std::string& where);

  std::string name_;
  Ros2BagContents contents_;
  BagTopics topics_;
  std::size_t scans_ = 0, index_ = 0, file_ = 0;
  std::unique_ptr<Ros2StorageReader> storage_;
  std::vector<std::string> file_topics_;  // this file's topic index → name
  std::optional<SE2> odometry_;
  std::vector<LaserMount> static_transforms_;
  std::string scan_frame_;
  std::optional<LaserMount> mount_;
};

/// The poses of a bag's nav_msgs/msg/Odometry topic (`topic`, or the only one) at their header
/// stamps, projected to the plane; a pose whose stamp does not advance is dropped.
Trajectory read_ros2_odometry(const std::filesystem::path& path, const std::string& topic = "");

enum class Ros2StorageKind { mcap, sqlite3 };
/// Parses "mcap" or "sqlite3"; std::invalid_argument otherwise.
Ros2StorageKind ros2_storage_from_string(const std::string& name);

/// Writes a simulated run as a rosbag2 folder `dir` (metadata.yaml and one storage file, zstd
/// chunks for MCAP), with the topics and messages of write_simulation_bag, in log-time order.
/// The folder appears whole or not at all.
void write_simulation_ros2_bag(const std::filesystem::path& dir, const sim::SimulatedRun& run,
                               Ros2StorageKind storage, const BagWriteTopics& topics = {});

}  // namespace a1slam::io

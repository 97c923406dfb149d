// io/sim_files.hpp — files around simulation and evaluation: world descriptions (YAML),
// gyro samples (CSV), benchmark relation files, and reading any trajectory we support.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/sim/simulator.hpp"

namespace a1slam::io {

/// A world from YAML:
///   name: lab
///   wall_height: 2.0            # m
///   segments: [[x1, y1, x2, y2], ...]
///   boxes: [[xmin, ymin, xmax, ymax], ...]
///   circles: [[cx, cy, r], ...]
/// Unknown keys and malformed entries are InputErrors naming the file.
sim::World read_world(const std::filesystem::path& path);
/// The YAML text of a world (boxes are written as their segments).
std::string format_world(const sim::World& world);

/// "time,yaw_rate" lines with a header; written atomically.
void write_imu_csv(const std::filesystem::path& path, const std::vector<sim::ImuSample>& imu);
std::vector<sim::ImuSample> read_imu_csv(const std::filesystem::path& path);

/// Relation files of the SLAM benchmark: "t1 t2 x y z roll pitch yaw" per line.
std::vector<eval::Relation> read_relations(const std::filesystem::path& path);

/// A trajectory from a TUM file, from a CARMEN log's laser pose fields (.log, .clf, .log.gz),
/// timed as LogReader times the log (broken stamps: scan order at `rate` Hz), or from a ROS 2
/// bag's nav_msgs/msg/Odometry topic (`odometry_topic`, or the only one); poses whose time does
/// not advance are dropped.
Trajectory read_trajectory(const std::filesystem::path& path, double rate = 10.0,
                           const std::string& odometry_topic = "");

}  // namespace a1slam::io

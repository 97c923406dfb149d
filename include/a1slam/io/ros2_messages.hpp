// io/ros2_messages.hpp — the ROS 2 messages a1slam reads from and writes to rosbag2 files, in
// their CDR form: sensor_msgs/msg/LaserScan, sensor_msgs/msg/Imu, nav_msgs/msg/Odometry,
// tf2_msgs/msg/TFMessage in; the simulator's runs (plus geometry_msgs/msg/PoseStamped for
// ground truth) out. Decoding never trusts a length it has not checked (io/cdr.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "a1slam/scan.hpp"
#include "a1slam/se2.hpp"

namespace a1slam::io {

namespace ros2_types {
inline constexpr const char* kLaserScan = "sensor_msgs/msg/LaserScan";
inline constexpr const char* kImu = "sensor_msgs/msg/Imu";
inline constexpr const char* kOdometry = "nav_msgs/msg/Odometry";
inline constexpr const char* kTf = "tf2_msgs/msg/TFMessage";
inline constexpr const char* kPoseStamped = "geometry_msgs/msg/PoseStamped";
}  // namespace ros2_types

/// "pkg/Type" (as old bags write types) → "pkg/msg/Type"; other names unchanged.
std::string canonical_ros2_type(std::string_view type);

/// builtin_interfaces/Time in seconds, rounded once from the exact nanosecond count (so a
/// stamp of whole microseconds reads as the same double as its decimal text).
double seconds_of_stamp(std::int32_t sec, std::uint32_t nanosec);
/// Nanoseconds since the epoch of a time in seconds (rounded to the nearest nanosecond).
std::int64_t nanoseconds_of(double seconds);

struct Ros2Scan {
  Scan scan;
  std::string frame;
};
struct Ros2Imu {
  double time = 0.0;
  double yaw_rate = 0.0;  ///< angular_velocity.z (rad/s)
};
struct Ros2Odometry {
  double time = 0.0;
  SE2 pose;  ///< pose.pose, projected to the plane
  std::string frame, child_frame;
};
struct Ros2Transform {
  double time = 0.0;
  std::string parent, child;
  double x = 0.0, y = 0.0, z = 0.0;
  Quaternion rotation;
};

/// Each throws InputError naming `where` when the bytes are not such a message.
Ros2Scan decode_laser_scan(std::string_view cdr, const std::string& where);
Ros2Imu decode_imu(std::string_view cdr, const std::string& where);
Ros2Odometry decode_odometry(std::string_view cdr, const std::string& where);
std::vector<Ros2Transform> decode_tf(std::string_view cdr, const std::string& where);

/// A scan as a driver publishes it: float32 fields, no return as +inf (REP 117), a dropout
/// (range 0 or below) as NaN.
std::string encode_laser_scan(const Scan& scan, const std::string& frame);
std::string encode_imu(double time, double yaw_rate, const std::string& frame);
std::string encode_odometry(double time, const SE2& pose, const std::string& frame,
                            const std::string& child_frame);
std::string encode_pose_stamped(double time, const SE2& pose, const std::string& frame);

/// The ros2msg definition text of a type written by a1slam (the message, then each type it
/// uses after a line of '='), as rosbag2 stores it with the topic; "" for other types.
std::string ros2_message_definition(std::string_view type);

}  // namespace a1slam::io

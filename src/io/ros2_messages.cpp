#include "a1slam/io/ros2_messages.hpp"

#include <cmath>
#include <limits>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/cdr.hpp"

namespace a1slam::io {

std::string canonical_ros2_type(std::string_view type) {
  const std::size_t slash = type.find('/');
  if (slash == std::string_view::npos || type.find('/', slash + 1) != std::string_view::npos)
    return std::string(type);
  return std::string(type.substr(0, slash)) + "/msg/" + std::string(type.substr(slash + 1));
}

double seconds_of_stamp(std::int32_t sec, std::uint32_t nanosec) {
  const std::int64_t ns = std::int64_t{sec} * 1'000'000'000 + std::int64_t{nanosec};
  return static_cast<double>(ns) / 1e9;
}

std::int64_t nanoseconds_of(double seconds) { return std::llround(seconds * 1e9); }

namespace {

struct Header {
  double time = 0.0;
  std::string frame;
};

Header read_header(CdrReader& in) {
  Header h;
  const std::int32_t sec = in.i32();
  const std::uint32_t nanosec = in.u32();
  h.time = seconds_of_stamp(sec, nanosec);
  h.frame = in.string();
  return h;
}

void write_header(CdrWriter& out, double time, const std::string& frame) {
  const std::int64_t ns = nanoseconds_of(time);
  const std::int64_t sec = ns >= 0 ? ns / 1'000'000'000 : (ns - 999'999'999) / 1'000'000'000;
  out.i32(static_cast<std::int32_t>(sec));
  out.u32(static_cast<std::uint32_t>(ns - sec * 1'000'000'000));
  out.string(frame);
}

Quaternion read_quaternion(CdrReader& in) {
  Quaternion q;
  q.x = in.f64();
  q.y = in.f64();
  q.z = in.f64();
  q.w = in.f64();
  return q;
}

void write_pose(CdrWriter& out, const SE2& pose) {
  const Quaternion q = quaternion_from_yaw(pose.theta());
  for (const double v : {pose.x(), pose.y(), 0.0, q.x, q.y, q.z, q.w}) out.f64(v);
}

std::vector<double> read_floats(CdrReader& in) {
  std::vector<double> v(in.sequence_size(4));
  for (double& x : v) x = in.f32();
  return v;
}

}  // namespace

Ros2Scan decode_laser_scan(std::string_view cdr, const std::string& where) {
  CdrReader in(cdr, where);
  Header header = read_header(in);
  ScanMetadata meta;
  meta.angle_min = in.f32();
  in.f32();  // angle_max follows from the others
  meta.angle_increment = in.f32();
  meta.time_increment = in.f32();
  meta.scan_time = in.f32();
  meta.range_min = in.f32();
  meta.range_max = in.f32();
  std::vector<double> ranges = read_floats(in);
  std::vector<double> intensities = read_floats(in);
  Ros2Scan out{Scan::uniform(header.time, meta, std::move(ranges)), std::move(header.frame)};
  if (intensities.size() == out.scan.size()) out.scan.intensities = std::move(intensities);
  return out;
}

Ros2Imu decode_imu(std::string_view cdr, const std::string& where) {
  CdrReader in(cdr, where);
  const Header header = read_header(in);
  read_quaternion(in);  // orientation
  in.f64_array(9);
  in.f64();
  in.f64();
  return {header.time, in.f64()};
}

Ros2Odometry decode_odometry(std::string_view cdr, const std::string& where) {
  CdrReader in(cdr, where);
  Header header = read_header(in);
  Ros2Odometry odom;
  odom.time = header.time;
  odom.frame = std::move(header.frame);
  odom.child_frame = in.string();
  const double x = in.f64(), y = in.f64();
  in.f64();  // z
  odom.pose = SE2(x, y, yaw_from_quaternion(read_quaternion(in)));
  return odom;
}

std::vector<Ros2Transform> decode_tf(std::string_view cdr, const std::string& where) {
  CdrReader in(cdr, where);
  // Each TransformStamped takes at least its stamp, two empty strings and 7 doubles.
  std::vector<Ros2Transform> transforms(in.sequence_size(8 + 8 + 56));
  for (Ros2Transform& t : transforms) {
    Header header = read_header(in);
    t.time = header.time;
    t.parent = std::move(header.frame);
    t.child = in.string();
    t.x = in.f64();
    t.y = in.f64();
    t.z = in.f64();
    t.rotation = read_quaternion(in);
  }
  return transforms;
}

std::string encode_laser_scan(const Scan& scan, const std::string& frame) {
  CdrWriter out;
  write_header(out, scan.timestamp, frame);
  const ScanMetadata& m = scan.metadata;
  const double last = scan.size() == 0 ? 0.0 : static_cast<double>(scan.size() - 1);
  for (const double v : {m.angle_min, m.angle_min + m.angle_increment * last, m.angle_increment,
                         m.time_increment, m.scan_time, m.range_min, m.range_max})
    out.f32(static_cast<float>(v));
  out.u32(static_cast<std::uint32_t>(scan.size()));
  for (const double r : scan.ranges) {
    out.f32(r >= m.range_max ? std::numeric_limits<float>::infinity()
            : r <= 0.0       ? std::numeric_limits<float>::quiet_NaN()
                             : static_cast<float>(r));
  }
  out.u32(static_cast<std::uint32_t>(scan.intensities.size()));
  for (const double v : scan.intensities) out.f32(static_cast<float>(v));
  return out.bytes();
}

std::string encode_imu(double time, double yaw_rate, const std::string& frame) {
  CdrWriter out;
  write_header(out, time, frame);
  for (const double v : {0.0, 0.0, 0.0, 1.0}) out.f64(v);
  out.f64(-1.0);  // orientation_covariance[0] = -1: no orientation estimate
  for (int i = 1; i < 9; ++i) out.f64(0.0);
  for (const double v : {0.0, 0.0, yaw_rate}) out.f64(v);
  for (int i = 0; i < 9 + 3 + 9; ++i) out.f64(0.0);
  return out.bytes();
}

std::string encode_odometry(double time, const SE2& pose, const std::string& frame,
                            const std::string& child_frame) {
  CdrWriter out;
  write_header(out, time, frame);
  out.string(child_frame);
  write_pose(out, pose);
  for (int i = 0; i < 36 + 6 + 36; ++i) out.f64(0.0);  // pose covariance, twist, its covariance
  return out.bytes();
}

std::string encode_pose_stamped(double time, const SE2& pose, const std::string& frame) {
  CdrWriter out;
  write_header(out, time, frame);
  write_pose(out, pose);
  return out.bytes();
}

namespace {

constexpr const char* kRule =
    "\n================================================================================\n";

std::string with_dependencies(std::string definition, std::initializer_list<const char*> uses) {
  for (const char* use : uses) definition += std::string(kRule) + use;
  return definition;
}

constexpr const char* kHeader =
    "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id";
constexpr const char* kTime = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec";
constexpr const char* kPose =
    "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation";
constexpr const char* kPoint = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z";
constexpr const char* kQuaternion =
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1";
constexpr const char* kVector3 = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z";

}  // namespace

std::string ros2_message_definition(std::string_view type) {
  if (type == ros2_types::kLaserScan)
    return with_dependencies(
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n"
        "float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n"
        "float32[] ranges\nfloat32[] intensities",
        {kHeader, kTime});
  if (type == ros2_types::kImu)
    return with_dependencies(
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
        "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
        "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
        "float64[9] linear_acceleration_covariance",
        {kHeader, kTime, kQuaternion, kVector3});
  if (type == ros2_types::kOdometry)
    return with_dependencies(
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
        "geometry_msgs/TwistWithCovariance twist",
        {kHeader, kTime,
         "MSG: geometry_msgs/PoseWithCovariance\ngeometry_msgs/Pose pose\nfloat64[36] covariance",
         kPose, kPoint, kQuaternion,
         "MSG: geometry_msgs/TwistWithCovariance\ngeometry_msgs/Twist twist\n"
         "float64[36] covariance",
         "MSG: geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
         kVector3});
  if (type == ros2_types::kPoseStamped)
    return with_dependencies("std_msgs/Header header\ngeometry_msgs/Pose pose",
                             {kHeader, kTime, kPose, kPoint, kQuaternion});
  return {};
}

}  // namespace a1slam::io

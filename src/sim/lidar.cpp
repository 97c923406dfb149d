#include "a1slam/sim/lidar.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace a1slam::sim {

Scan simulate_sweep(const World& world, const BodyMotion& motion, const LidarSettings& lidar,
                    double start_time, std::mt19937_64& rng) {
  ScanMetadata m;
  const bool full_turn = lidar.field_of_view_deg >= 360.0;
  const double fov = lidar.field_of_view_deg * std::numbers::pi / 180.0;
  m.angle_min = full_turn ? -std::numbers::pi : -0.5 * fov;
  m.angle_increment = 2.0 * std::numbers::pi / lidar.beams;
  m.range_min = lidar.range_min;
  m.range_max = lidar.range_max;
  m.scan_time = 1.0 / lidar.rate;
  m.time_increment = lidar.motion_distortion ? m.scan_time / lidar.beams : 0.0;
  m.timing_stated = true;
  // Less than a turn: both edges' beams, as a SICK LMS's 181 over 180°.
  const auto beams =
      static_cast<std::size_t>(full_turn ? lidar.beams : std::lround(fov / m.angle_increment) + 1);
  Scan scan = Scan::uniform(start_time, m, std::vector<double>(beams));
  std::normal_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const double t = lidar.motion_distortion ? start_time + scan.relative_times[i] : start_time;
    const BodyState body = motion.at(t);
    // Beam direction: in the scan plane of the body, tilted by roll and pitch, then yawed.
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(body.pose.theta(), Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(body.pitch, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(body.roll, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    const Eigen::Vector3d direction =
        tilt * Eigen::Vector3d(std::cos(scan.angles[i]), std::sin(scan.angles[i]), 0.0);
    const Eigen::Vector3d origin(body.pose.x(), body.pose.y(), lidar.height);
    const double range = world.cast(origin, direction);
    double& out = scan.ranges[i];
    if (u(rng) < lidar.dropout) {
      out = 0.0;
    } else if (!std::isfinite(range) || range >= lidar.range_max) {
      out = lidar.range_max;
    } else {
      out = range + (lidar.noise_abs + lidar.noise_rel * range) * unit(rng);
      if (out >= lidar.range_max) out = lidar.range_max;
      if (out < lidar.range_min) out = 0.0;
    }
  }
  return scan;
}

}  // namespace a1slam::sim

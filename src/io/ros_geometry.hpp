// ros_geometry.hpp — yaw ↔ geometry_msgs/Quaternion, for the ROS-facing units (the bag reader
// and the node). Internal: needs ROS's headers.
#pragma once

#include <geometry_msgs/Quaternion.h>

#include "a1slam/se2.hpp"

namespace a1slam::ros_geometry {

inline double yaw_of(const geometry_msgs::Quaternion& q) {
  return yaw_from_quaternion({q.x, q.y, q.z, q.w});
}

inline geometry_msgs::Quaternion quaternion_of(double yaw) {
  const Quaternion q = quaternion_from_yaw(yaw);
  geometry_msgs::Quaternion m;
  m.z = q.z;
  m.w = q.w;
  return m;
}

}  // namespace a1slam::ros_geometry

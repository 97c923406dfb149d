<?xml version="1.0"?>
<package format="2">
  <name>a1slam</name>
  <version>0.1.0</version>
  <description>Fast 2D LiDAR SLAM for legged robots: sliding-window GICP skip factors, incremental pose graph.</description>
  <maintainer email="a1slam@example.invalid">a1slam developers</maintainer>
  <license>BSD-3-Clause</license>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>std_srvs</depend>
</package>

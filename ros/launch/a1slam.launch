<!-- a1slam_node with the original A1 SLAM topics. Needs ROS_PACKAGE_PATH to hold the build's
     ros_package directory (see README: "The ROS node"). -->
<launch>
  <arg name="scan_topic" default="/slamware_ros_sdk_server_node/scan"/>
  <arg name="imu_topic" default="/imu"/>
  <arg name="odom_topic" default="/odom"/>
  <arg name="use_imu" default="false"/>
  <arg name="use_odometry" default="false"/>
  <arg name="use_sim_time" default="false"/>
  <arg name="config_file" default=""/>
  <arg name="output_dir" default="$(env HOME)/a1slam_output"/>
  <arg name="rviz" default="false"/>
  <!-- mapping, or localization in a saved map: session_file (a1slam's session) or map_file
       (a map_server YAML); in mapping, session_file is where the session is saved -->
  <arg name="mode" default="mapping"/>
  <arg name="session_file" default=""/>
  <arg name="map_file" default=""/>

  <param name="use_sim_time" value="$(arg use_sim_time)"/>
  <node name="a1slam" pkg="a1slam" type="a1slam_node" output="screen">
    <param name="scan_topic" value="$(arg scan_topic)"/>
    <param name="imu_topic" value="$(arg imu_topic)"/>
    <param name="odom_topic" value="$(arg odom_topic)"/>
    <param name="config_file" value="$(arg config_file)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="session_file" value="$(arg session_file)"/>
    <param name="map_file" value="$(arg map_file)"/>
    <param name="motion/use_imu" value="$(arg use_imu)"/>
    <param name="motion/use_odometry" value="$(arg use_odometry)"/>
    <param name="map_frame" value="map"/>
    <param name="odom_frame" value="odom"/>
    <param name="base_frame" value="base_link"/>
    <param name="traj_rate" value="1.0"/>
    <param name="map_rate" value="1.0"/>
  </node>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find a1slam)/rviz/a1slam.rviz"/>
</launch>

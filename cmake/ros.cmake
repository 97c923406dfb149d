# ROS1 from Debian's packages, without a catkin workspace. Their CMake configs pull in
# ament/pluginlib (which needs Debian's own Python modules), so use pkg-config for roscpp and
# plain find_library for rosbag_storage, whose .pc file names a pluginlib.pc Debian lacks.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(ROSCPP QUIET IMPORTED_TARGET roscpp rosconsole roscpp_serialization rostime console_bridge)
  pkg_check_modules(TF2 QUIET IMPORTED_TARGET tf2_ros tf2)
endif()
find_library(ROSBAG_STORAGE_LIBRARY rosbag_storage)
find_library(CLASS_LOADER_LIBRARY class_loader)
find_library(ROSLZ4_LIBRARY roslz4)
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h)
# Debian ships pluginlib and what it includes (needed by rosbag's headers) in the ROS 2
# layout, one directory deeper than ROS1 code expects.
find_path(PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
set(ROS2_STYLE_INCLUDE_DIRS)
foreach(package class_loader rcutils rcpputils ament_index_cpp)
  if(EXISTS /usr/include/${package}/${package})
    list(APPEND ROS2_STYLE_INCLUDE_DIRS /usr/include/${package})
  endif()
endforeach()
if(ROSCPP_FOUND AND TF2_FOUND AND ROSBAG_STORAGE_LIBRARY AND ROSBAG_INCLUDE_DIR AND PLUGINLIB_INCLUDE_DIR)
  set(A1SLAM_HAVE_ROS ON)
  add_library(a1slam_ros_deps INTERFACE)
  target_link_libraries(a1slam_ros_deps INTERFACE PkgConfig::ROSCPP ${ROSBAG_STORAGE_LIBRARY}
    ${ROSLZ4_LIBRARY} ${CLASS_LOADER_LIBRARY})
  target_include_directories(a1slam_ros_deps SYSTEM INTERFACE ${ROSBAG_INCLUDE_DIR} ${PLUGINLIB_INCLUDE_DIR}
    ${ROS2_STYLE_INCLUDE_DIRS})
else()
  message(WARNING "ROS1 packages not found: building without the bag reader and the node")
endif()

# The ROS1 node: Debian's roscpp and tf2_ros, no catkin workspace.
add_executable(a1slam_node a1slam_node.cpp)
# ROS1's generated message headers need C++17 (std::allocator<void>::rebind is gone in 20).
set_target_properties(a1slam_node PROPERTIES CXX_STANDARD 17)
target_link_libraries(a1slam_node PRIVATE a1slam_io a1slam_ros_deps PkgConfig::TF2 a1slam_warnings)
target_include_directories(a1slam_node PRIVATE ${PROJECT_SOURCE_DIR}/src/io)  # ros_geometry.hpp
install(TARGETS a1slam_node)
install(DIRECTORY launch rviz DESTINATION share/a1slam)

# A ROS package directory in the build (package.xml, launch, rviz, the node) so that
# roslaunch finds the node with ROS_PACKAGE_PATH=<build>/ros_package, no catkin workspace.
set(A1SLAM_ROS_PACKAGE ${CMAKE_BINARY_DIR}/ros_package/a1slam)
file(MAKE_DIRECTORY ${A1SLAM_ROS_PACKAGE})
foreach(item package.xml launch rviz)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${item} ${A1SLAM_ROS_PACKAGE}/${item} SYMBOLIC)
endforeach()
add_custom_command(TARGET a1slam_node POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:a1slam_node> ${A1SLAM_ROS_PACKAGE}/a1slam_node)

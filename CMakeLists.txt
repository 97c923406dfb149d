cmake_minimum_required(VERSION 3.25)
project(a1slam VERSION 0.1.0 LANGUAGES CXX)

option(A1SLAM_WITH_ROS "Build the ROS1 bag reader and node (needs Debian's ROS1 packages)" ON)
option(A1SLAM_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(A1SLAM_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(A1SLAM_FUZZ "Build the libFuzzer targets of the parsers (clang; see make fuzz)" OFF)
option(A1SLAM_WITH_PYTHON "Build the Python module (when pybind11 and Python 3 are found)" ON)
option(A1SLAM_PARALLEL_STD_THREADS "Parallel on plain threads instead of TBB (make tsan)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# ROS 2 bags: SQLite3 storage, MCAP chunk compression.
find_package(SQLite3 REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

add_library(a1slam_warnings INTERFACE)
target_compile_options(a1slam_warnings INTERFACE -Wall -Wextra -Wpedantic)

# The pure core: geometry, scans, registration, graph, solver, map, simulator and evaluator.
# No file formats, no YAML, no ROS, no printing.
add_library(a1slam_core
  src/se2.cpp src/scan.cpp src/trajectory.cpp src/parallel.cpp src/preprocess.cpp src/gicp.cpp
  src/robust_kernel.cpp src/pose_graph.cpp src/solver.cpp src/sliding_window.cpp src/config.cpp src/pipeline.cpp src/occupancy_grid.cpp
  src/correlative_matcher.cpp src/motion_model.cpp src/factor_policy.cpp src/frontend.cpp
  src/loop_closure.cpp src/place_descriptor.cpp src/global_optimizer.cpp src/localizer.cpp
  src/sim/world.cpp src/sim/motion.cpp src/sim/lidar.cpp src/sim/simulator.cpp
  src/eval/consistency.cpp src/eval/places.cpp
  src/eval/metrics.cpp)
add_library(a1slam::core ALIAS a1slam_core)
target_include_directories(a1slam_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(a1slam_core PUBLIC Eigen3::Eigen TBB::tbb Threads::Threads PRIVATE $<BUILD_INTERFACE:nanoflann::nanoflann> $<BUILD_INTERFACE:a1slam_warnings>)
set_target_properties(a1slam_core PROPERTIES OUTPUT_NAME a1slam_core EXPORT_NAME core)
if(A1SLAM_PARALLEL_STD_THREADS)
  target_compile_definitions(a1slam_core PRIVATE A1SLAM_PARALLEL_STD_THREADS)
endif()

set(A1SLAM_HAVE_ROS OFF)
if(A1SLAM_WITH_ROS)
  include(cmake/ros.cmake)
endif()

# Readers and writers for files: CARMEN, TUM, g2o, YAML config, map_server, PNG, JSON stats.
add_library(a1slam_io
  src/io/atomic_file.cpp src/io/carmen.cpp src/io/tum.cpp src/io/sim_files.cpp
  src/io/config_yaml.cpp src/io/g2o.cpp src/io/log_reader.cpp src/io/run_outputs.cpp src/io/map_files.cpp
  src/io/bag_structure.cpp src/io/session.cpp src/io/bag_source.cpp
  src/io/cdr.cpp src/io/ros2_messages.cpp src/io/mcap.cpp src/io/sqlite_bag.cpp src/io/ros2_bag.cpp
  src/io/scan_records.cpp src/io/report.cpp)
add_library(a1slam::io ALIAS a1slam_io)
target_link_libraries(a1slam_io PUBLIC a1slam_core PRIVATE yaml-cpp ZLIB::ZLIB PNG::PNG PkgConfig::CAIRO
  SQLite::SQLite3 PkgConfig::ZSTD PkgConfig::LZ4
  $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> fmt::fmt $<BUILD_INTERFACE:a1slam_warnings>)
set_target_properties(a1slam_io PROPERTIES EXPORT_NAME io)
if(A1SLAM_HAVE_ROS)
  # ROS1's generated message headers need C++17 (std::allocator<void>::rebind is gone in 20).
  add_library(a1slam_bag OBJECT src/io/bag.cpp)
  set_target_properties(a1slam_bag PROPERTIES CXX_STANDARD 17)
  target_link_libraries(a1slam_bag PRIVATE a1slam_core a1slam_ros_deps a1slam_warnings)
  target_sources(a1slam_io PRIVATE $<TARGET_OBJECTS:a1slam_bag>)
  target_link_libraries(a1slam_io PRIVATE $<BUILD_INTERFACE:a1slam_ros_deps>)
else()
  target_sources(a1slam_io PRIVATE src/io/bag_unavailable.cpp)
endif()

add_subdirectory(apps)
set(A1SLAM_HAVE_PYTHON OFF)
if(A1SLAM_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(A1SLAM_HAVE_ROS)
  add_subdirectory(ros)
endif()
if(A1SLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(A1SLAM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(A1SLAM_BUILD_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS a1slam_core a1slam_io EXPORT a1slamTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT a1slamTargets NAMESPACE a1slam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/a1slam)
configure_package_config_file(cmake/a1slamConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/a1slamConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/a1slam)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/a1slamConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/a1slamConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/a1slamConfigVersion.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/a1slam)

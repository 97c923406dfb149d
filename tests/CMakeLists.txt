find_package(GTest REQUIRED)
include(GoogleTest)

# One executable, one file per concept; ctest runs the cases in parallel.
add_executable(a1slam_tests
  test_se2.cpp test_scan.cpp test_trajectory.cpp test_tum.cpp test_carmen.cpp
  test_simulator.cpp test_metrics.cpp test_consistency.cpp test_sim_files.cpp
  test_preprocess.cpp test_gicp.cpp test_pipeline.cpp test_factor_policy.cpp test_motion_model.cpp
  test_correlative_matcher.cpp test_place_descriptor.cpp test_loop_closure.cpp test_config_yaml.cpp test_g2o.cpp test_solver.cpp test_cli.cpp test_reliability.cpp test_bad_data.cpp test_bag.cpp test_ros2_bag.cpp test_occupancy_grid.cpp test_sliding_window.cpp test_session.cpp test_report.cpp test_localization.cpp)
target_link_libraries(a1slam_tests PRIVATE a1slam_io GTest::gtest_main fmt::fmt nlohmann_json::nlohmann_json PkgConfig::CAIRO a1slam_warnings)
add_dependencies(a1slam_tests a1slam)
target_compile_definitions(a1slam_tests PRIVATE
  A1SLAM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  A1SLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  A1SLAM_CLI="$<TARGET_FILE:a1slam>")
gtest_discover_tests(a1slam_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The fuzz targets' seeds and every finding kept as a regression, replayed through the same
# parsers in the normal (and the sanitizer) build.
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz/parsers.cmake)
add_executable(fuzz_replay fuzz/replay.cpp)
target_link_libraries(fuzz_replay PRIVATE a1slam_io fmt::fmt ZLIB::ZLIB a1slam_warnings)
foreach(parser ${A1SLAM_FUZZ_PARSERS})
  add_test(NAME FuzzReplay.${parser}
           COMMAND fuzz_replay ${parser} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${parser}
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${parser})
endforeach()

# The ROS node against a real rosmaster (Debian's ros-core), when ROS is built in.
find_program(ROSCORE roscore)
if(A1SLAM_HAVE_ROS AND ROSCORE)
  add_test(NAME RosNode.EndToEndOnRosmaster
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ros_e2e.sh $<TARGET_FILE:a1slam> $<TARGET_FILE:a1slam_node>)
  set_tests_properties(RosNode.EndToEndOnRosmaster PROPERTIES TIMEOUT 300)
endif()
if(A1SLAM_HAVE_ROS AND ROSCORE)
  add_test(NAME RosNode.LaunchFileResolvesTheBuiltNode
           COMMAND sh -c "ROS_HOME=$(mktemp -d) ROS_PACKAGE_PATH=${CMAKE_BINARY_DIR}/ros_package roslaunch --args /a1slam ${PROJECT_SOURCE_DIR}/ros/launch/a1slam.launch | grep -q ros_package/a1slam/a1slam_node")
endif()

# The Python module (pytest, Debian's python3-pytest), importable from build/python.
if(A1SLAM_HAVE_PYTHON)
  add_test(NAME Python.Module
           COMMAND ${A1SLAM_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Module PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;A1SLAM_CLI=$<TARGET_FILE:a1slam>"
    TIMEOUT 600)
endif()

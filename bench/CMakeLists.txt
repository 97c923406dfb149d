find_package(benchmark REQUIRED)

# PCL is large: compared against only when asked for (make bench: -DA1SLAM_BENCH_PCL=ON after
# make bench-deps installed it), so that the normal build never configures it.
option(A1SLAM_BENCH_PCL "Compare bench_gicp against PCL's GICP (needs libpcl-dev)" OFF)
if(A1SLAM_BENCH_PCL)
  # Not find_package(PCL): Debian's PCL config pulls in VTK, whose config needs MPI targets.
  # GICP needs neither; take the headers and the few libraries directly.
  find_path(PCL_INCLUDE_DIRS pcl/registration/gicp.h PATH_SUFFIXES pcl-1.13 pcl-1.12 REQUIRED)
  set(PCL_LIBRARIES)
  foreach(lib pcl_registration pcl_features pcl_filters pcl_search pcl_kdtree pcl_octree pcl_sample_consensus pcl_common)
    find_library(PCL_${lib} ${lib} REQUIRED)
    list(APPEND PCL_LIBRARIES ${PCL_${lib}})
  endforeach()
  find_library(FLANN_LIBRARY flann_cpp REQUIRED)
  list(APPEND PCL_LIBRARIES ${FLANN_LIBRARY})
  set(PCL_FOUND ON)
endif()

add_executable(bench_gicp bench_gicp.cpp)
target_link_libraries(bench_gicp PRIVATE a1slam_core benchmark::benchmark a1slam_warnings)
target_include_directories(bench_gicp PRIVATE ${PROJECT_SOURCE_DIR}/tests)
if(PCL_FOUND)
  target_compile_definitions(bench_gicp PRIVATE A1SLAM_BENCH_PCL=1)
  target_include_directories(bench_gicp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_gicp PRIVATE ${PCL_LIBRARIES})
  message(STATUS "bench_gicp: comparing against PCL (${PCL_INCLUDE_DIRS})")
endif()

add_executable(bench_correlative bench_correlative.cpp)
target_link_libraries(bench_correlative PRIVATE a1slam_core benchmark::benchmark a1slam_warnings)
target_include_directories(bench_correlative PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE a1slam_io nlohmann_json::nlohmann_json a1slam_warnings)

# Ceres (make bench-deps installs it): bench_solver compares our solvers against it. Built
# whenever Ceres is found; the project itself never links it.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  add_executable(bench_solver bench_solver.cpp)
  target_link_libraries(bench_solver PRIVATE a1slam_core Ceres::ceres benchmark::benchmark a1slam_warnings)
  message(STATUS "bench_solver: comparing against Ceres ${Ceres_VERSION}")
endif()

add_executable(bench_ros2_bag bench_ros2_bag.cpp)
target_link_libraries(bench_ros2_bag PRIVATE a1slam_io benchmark::benchmark a1slam_warnings)

add_executable(bench_localization bench_localization.cpp)
target_link_libraries(bench_localization PRIVATE a1slam_core fmt::fmt benchmark::benchmark a1slam_warnings)

find_package(benchmark REQUIRED)

# PCL is large: compared against only when asked for (make bench: -DA1SLAM_BENCH_PCL=ON after
# make bench-deps installed it), so that the normal build never configures it.
option(A1SLAM_BENCH_PCL "Compare bench_gicp against PCL's GICP (needs libpcl-dev)" OFF)
if(A1SLAM_BENCH_PCL)
  find_package(PCL 1.12 REQUIRED COMPONENTS common registration kdtree search)
endif()

add_executable(bench_gicp bench_gicp.cpp)
target_link_libraries(bench_gicp PRIVATE a1slam_core benchmark::benchmark a1slam_warnings)
target_include_directories(bench_gicp PRIVATE ${PROJECT_SOURCE_DIR}/tests)
if(PCL_FOUND)
  target_compile_definitions(bench_gicp PRIVATE A1SLAM_BENCH_PCL=1)
  target_include_directories(bench_gicp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_gicp PRIVATE ${PCL_LIBRARIES})
  message(STATUS "bench_gicp: comparing against PCL ${PCL_VERSION}")
endif()

add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE a1slam_io nlohmann_json::nlohmann_json a1slam_warnings)

find_package(benchmark REQUIRED)

# PCL is large: only used when installed (make bench-deps), never required.
find_package(PCL 1.12 QUIET COMPONENTS common registration kdtree search)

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

add_executable(a1slam a1slam.cpp cmd_info.cpp cmd_simulate.cpp cmd_eval.cpp cmd_run.cpp cmd_map.cpp cmd_report.cpp cmd_localize.cpp progress.cpp stop_signals.cpp)
target_link_libraries(a1slam PRIVATE a1slam_io CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json a1slam_warnings)
target_compile_definitions(a1slam PRIVATE A1SLAM_VERSION="${PROJECT_VERSION}")
install(TARGETS a1slam)

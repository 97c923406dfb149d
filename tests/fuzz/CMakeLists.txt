# libFuzzer targets, one per parser (make fuzz builds them with clang, ASan and UBSan, and
# runs each for a bounded time from its seed corpus in corpus/<parser>/). The parsers are
# listed once, in A1SLAM_FUZZ_PARSERS (tests/CMakeLists.txt).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "A1SLAM_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/parsers.cmake)
foreach(parser ${A1SLAM_FUZZ_PARSERS})
  add_executable(fuzz_${parser} fuzz_parser.cpp)
  target_compile_definitions(fuzz_${parser} PRIVATE A1SLAM_FUZZ_PARSER="${parser}")
  target_link_libraries(fuzz_${parser} PRIVATE a1slam_io ZLIB::ZLIB)
  target_link_options(fuzz_${parser} PRIVATE -fsanitize=fuzzer)
endforeach()

// One libFuzzer target per parser, chosen at compile time by A1SLAM_FUZZ_PARSER.
#include <cstdint>
#include <cstdlib>

#include "parsers.hpp"

// libFuzzer ends a bounded run with exit(), so the input files go with it.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::atexit(a1slam::fuzz::remove_input_files);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    a1slam::fuzz::parse_as(A1SLAM_FUZZ_PARSER,
                           std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const a1slam::io::InputError&) {
    // Refused, with a message: what bad input should get.
  }
  return 0;
}

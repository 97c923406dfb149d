// fuzz_replay PARSER DIR...: every file in the directories through the parser, as the fuzz
// target would (run by ctest on the seeds and on every finding kept as a regression).
#include <fmt/core.h>

#include <exception>

#include "parsers.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    fmt::print(stderr, "usage: fuzz_replay PARSER DIR...\n");
    return 2;
  }
  std::size_t files = 0, refused = 0;
  for (int d = 2; d < argc; ++d) {
    if (!std::filesystem::is_directory(argv[d])) continue;
    for (const auto& entry : std::filesystem::directory_iterator(argv[d])) {
      ++files;
      const std::string bytes = a1slam::io::read_file(entry.path());
      try {
        a1slam::fuzz::parse_as(argv[1], bytes);
      } catch (const a1slam::io::InputError&) {
        ++refused;
      } catch (const std::exception& e) {
        fmt::print(stderr, "{}: not an InputError: {}\n", entry.path().string(), e.what());
        return 1;
      }
    }
  }
  a1slam::fuzz::remove_input_files();
  fmt::print("{} {} inputs: {} read, {} refused with a clear error\n", files, argv[1],
             files - refused, refused);
  return files > 0 ? 0 : 1;
}

// io/atomic_file.hpp — writing output files so that a reader never sees half of one.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace a1slam::io {

/// Bad input: a file that is missing, malformed or of the wrong kind. The message names the
/// file and, where there is one, the line ("path:line: what is wrong").
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `contents` to `path` through a temporary file in the same directory and a rename, so
/// that `path` holds either the old or the new contents. Creates missing parent directories.
/// Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view contents);

/// Reads a whole file; throws InputError naming the path when it cannot.
std::string read_file(const std::filesystem::path& path);

}  // namespace a1slam::io

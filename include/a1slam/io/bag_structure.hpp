// io/bag_structure.hpp — the record structure of a ROS1 bag (format 2.0), checked before
// rosbag_storage reads the file: rosbag trusts every length and offset it finds, and one
// corrupt byte in them crashes it (SIGBUS, SIGSEGV) instead of failing.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace a1slam::io {

/// Throws InputError naming the file and the byte offset of the first record length, field,
/// chunk or index entry that does not fit. Uncompressed chunks are checked record by record;
/// compressed ones (bz2, lz4) by their sizes and index offsets only.
void check_bag_structure(const std::filesystem::path& path);
/// The same on a bag's bytes; `name` is used in the messages.
void check_bag_structure(std::string_view bytes, const std::string& name);

}  // namespace a1slam::io

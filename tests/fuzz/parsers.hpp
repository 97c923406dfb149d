// parsers.hpp — the parsers under fuzzing, by name, for the libFuzzer targets and the replay
// of their seeds and findings in ctest. A parser may accept an input or refuse it with
// io::InputError; anything else (another exception, a sanitizer report, a crash, a hang) is a
// finding.
#pragma once

#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

#include "a1slam/config.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/bag_structure.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/ros2_bag.hpp"
#include "a1slam/io/ros2_messages.hpp"
#include "a1slam/io/ros2_storage.hpp"
#include "a1slam/io/scan_records.hpp"
#include "a1slam/io/session.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/io/tum.hpp"

namespace a1slam::fuzz {

// The readers take paths: each input goes through one file of this process's own.
inline std::filesystem::path input_file() {
  return std::filesystem::temp_directory_path() /
         ("a1slam-fuzz-" + std::to_string(::getpid()) + ".input");
}

// The input file and the rosbag2 folder made beside it, removed when the process is done.
inline void remove_input_files() {
  std::error_code ignored;
  std::filesystem::remove(input_file(), ignored);
  std::filesystem::remove_all(input_file().string() + ".bag", ignored);
}

// A session with its size and checksum made to match its contents, so that the fuzzer's
// mutations reach the sections instead of stopping at the checksum.
inline void parse_session_contents(std::string_view bytes) {
  constexpr std::size_t kHeader = 24;  // magic 8, version 4, size 8, CRC-32 4
  std::string fixed(bytes);
  if (fixed.size() >= kHeader) {
    const std::uint64_t size = fixed.size() - kHeader;
    const auto crc = static_cast<std::uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(fixed.data() + kHeader),
              static_cast<uInt>(size)));
    std::memcpy(fixed.data() + 12, &size, sizeof size);
    std::memcpy(fixed.data() + 20, &crc, sizeof crc);
  }
  io::restore_pipeline(io::parse_session(fixed, "fuzz.a1s"), "fuzz.a1s");
}

// A ROS 2 message of the kind the first byte names, decoded from the rest.
inline void decode_ros2_message(std::string_view bytes) {
  if (bytes.empty()) return;
  const std::string_view cdr = bytes.substr(1);
  switch (static_cast<unsigned char>(bytes[0]) % 4) {
    case 0:
      io::decode_laser_scan(cdr, "fuzz");
      break;
    case 1:
      io::decode_imu(cdr, "fuzz");
      break;
    case 2:
      io::decode_odometry(cdr, "fuzz");
      break;
    default:
      io::decode_tf(cdr, "fuzz");
  }
}

// Every message of a storage file, and each of a type a1slam reads decoded.
inline void read_ros2_storage(io::Ros2StorageReader& storage) {
  io::StoredMessage m;
  while (storage.next(&m)) {
    const std::string type = io::canonical_ros2_type(storage.summary().topics.at(m.topic).type);
    if (type == io::ros2_types::kLaserScan) io::decode_laser_scan(m.data, "fuzz");
    if (type == io::ros2_types::kImu) io::decode_imu(m.data, "fuzz");
    if (type == io::ros2_types::kOdometry) io::decode_odometry(m.data, "fuzz");
    if (type == io::ros2_types::kTf) io::decode_tf(m.data, "fuzz");
  }
}

/// Feeds `bytes` to the parser called `parser`. Returns normally or throws io::InputError;
/// anything else is a bug.
inline void parse_as(std::string_view parser, std::string_view bytes) {
  const std::filesystem::path file = input_file();
  if (parser == "bag") return io::check_bag_structure(bytes, "fuzz.bag");
  if (parser == "session") return parse_session_contents(bytes);
  if (parser == "scans") {
    io::parse_scan_records(std::string(bytes), "fuzz.tsv");
    return;
  }
  if (parser == "config") {
    SlamConfig config;
    io::apply_config_yaml(std::string(bytes), "fuzz.yaml", &config);
    return;
  }
  const auto write_bytes = [&](const std::filesystem::path& to) {
    std::FILE* f = std::fopen(to.c_str(), "wb");
    if (f == nullptr) throw std::runtime_error("cannot write " + to.string());
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  };
  write_bytes(file);
  if (parser == "mcap") {
    read_ros2_storage(*io::open_mcap(file));
  } else if (parser == "db3") {
    read_ros2_storage(*io::open_sqlite_bag(file));
  } else if (parser == "ros2msg") {
    decode_ros2_message(bytes);
  } else if (parser == "metadata") {
    // A rosbag2 folder with this metadata.yaml and no storage files beside it.
    const std::filesystem::path dir = file.string() + ".bag";
    std::filesystem::create_directories(dir);
    // Written, not copied: copy_file's in-kernel copy fails with EINTR under libFuzzer's
    // timer signal (a CI run's finding), stdio's write does not.
    write_bytes(dir / "metadata.yaml");
    io::inspect_ros2_bag(dir);
  } else if (parser == "carmen") {
    io::LogReader reader(file, {});
    while (reader.next()) {
    }
  } else if (parser == "tum") {
    io::read_tum(file);
  } else if (parser == "g2o") {
    io::read_g2o(file);
  } else if (parser == "imu") {
    io::read_imu_csv(file);
  } else if (parser == "relations") {
    io::read_relations(file);
  } else if (parser == "world") {
    io::read_world(file);
  } else {
    throw std::logic_error("no parser called " + std::string(parser));
  }
}

}  // namespace a1slam::fuzz

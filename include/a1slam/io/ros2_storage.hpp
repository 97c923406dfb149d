// io/ros2_storage.hpp — the two storage files of rosbag2: MCAP (the open container format:
// records, chunks compressed with zstd or lz4, a summary section) and SQLite3 `.db3` (tables
// `topics` and `messages`). Messages come out as raw bytes with their topic and log time;
// decoding them is io/ros2_messages.hpp's job, and a folder with metadata.yaml io/ros2_bag.hpp's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace a1slam::io {

struct Ros2Topic {
  std::string name;
  std::string type;  ///< as the file writes it ("nav_msgs/msg/Odometry", old bags "pkg/Type")
  std::string serialization_format;  ///< "cdr" for ROS 2 messages
  std::uint64_t message_count = 0;
};

/// What a storage file holds, known before its messages are read.
struct Ros2StorageSummary {
  std::vector<Ros2Topic> topics;  ///< including topics without messages
  std::uint64_t messages = 0;
  std::int64_t start_ns = 0, end_ns = 0;  ///< log times of the first and last message
  std::string description;  ///< e.g. "mcap, profile ros2, written by libmcap 1.1.0, 1 zstd chunk"
};

struct StoredMessage {
  std::size_t topic = 0;      ///< index into the summary's topics
  std::int64_t log_time = 0;  ///< ns since the epoch, when it was recorded
  std::string_view data;      ///< valid until the next call to next()
};

class Ros2StorageReader {
 public:
  virtual ~Ros2StorageReader() = default;
  virtual const Ros2StorageSummary& summary() const = 0;
  /// The next message in log-time order (within a chunk; files keep their chunks in order).
  /// False at the end. Throws InputError naming the file and byte or row on corrupt data.
  virtual bool next(StoredMessage* message) = 0;
};

/// Opens an `.mcap` or `.db3` file by its extension; throws InputError naming it.
std::unique_ptr<Ros2StorageReader> open_ros2_storage(const std::filesystem::path& path);
std::unique_ptr<Ros2StorageReader> open_mcap(const std::filesystem::path& path);
std::unique_ptr<Ros2StorageReader> open_sqlite_bag(const std::filesystem::path& path);

enum class McapCompression { none, zstd, lz4 };

class Ros2StorageWriter {
 public:
  virtual ~Ros2StorageWriter() = default;
  /// A topic with its type's ros2msg definition; returns its id for write().
  virtual std::size_t add_topic(const std::string& name, const std::string& type,
                                const std::string& definition) = 0;
  virtual void write(std::size_t topic, std::int64_t log_time, std::string_view cdr) = 0;
  /// Completes the file (MCAP: the last chunk, the summary and footer; SQLite: the commit).
  virtual void finish() = 0;
};

std::unique_ptr<Ros2StorageWriter> create_mcap(const std::filesystem::path& path,
                                               McapCompression compression);
std::unique_ptr<Ros2StorageWriter> create_sqlite_bag(const std::filesystem::path& path);

}  // namespace a1slam::io

// io/log_reader.hpp — one reader for every input the runner accepts (CARMEN logs, ROS1 bags),
// yielding scans (with the odometry pose logged with them) and gyro samples in file order.
// Nothing else needs to know file formats.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "a1slam/io/bag.hpp"
#include "a1slam/io/carmen.hpp"

namespace a1slam::io {

struct LogOptions {
  bool strict = false;      ///< a malformed record is an error instead of a skipped warning
  double sweep_time = 0.0;  ///< s; CARMEN logs record none: beams spread over this (0: the log's
                            ///< PARAM, else simultaneous)
  std::function<void(const std::string&)> on_warning;
  BagTopics topics;  ///< bags: which topics to read (empty: detected)
};

struct LogScan {
  Scan scan;
  std::optional<SE2> odometry;  ///< odometry pose at the scan timestamp, if the log has it
  std::string where;            ///< "file:line" (CARMEN) or "file:message N" (bag), for messages
};

struct LogImu {
  double time = 0.0;      ///< s
  double yaw_rate = 0.0;  ///< rad/s
};

using LogRecord = std::variant<LogScan, LogImu>;

class LogReader {
 public:
  /// Opens a ROS1 bag (.bag) or a CARMEN log (anything else); throws InputError naming it.
  LogReader(const std::filesystem::path& path, const LogOptions& options);
  std::optional<LogRecord> next();
  /// The next scan, skipping gyro samples.
  std::optional<LogScan> next_scan();
  /// Scans in the input (CARMEN: by reading it once through), for progress bars.
  std::size_t count_scans() const;
  std::string summary() const;  ///< what was read and skipped

 private:
  std::filesystem::path path_;
  std::unique_ptr<CarmenReader> carmen_;
  std::unique_ptr<BagReader> bag_;
};

/// Whether a path names a ROS1 bag (by its extension).
bool is_bag(const std::filesystem::path& path);

}  // namespace a1slam::io

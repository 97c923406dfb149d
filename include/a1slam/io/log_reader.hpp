// io/log_reader.hpp — one reader for every input the runner accepts (CARMEN logs, ROS1 and
// ROS 2 bags), yielding scans (with the odometry pose logged with them) and gyro samples in
// file order. Nothing else needs to know file formats.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "a1slam/io/bag.hpp"
#include "a1slam/io/carmen.hpp"
#include "a1slam/io/ros2_bag.hpp"

namespace a1slam::io {

/// Where scan times come from. `automatic`: the log's own, unless they cannot be times (all
/// one value, most not after the previous, as when printed with too few digits or wrapped),
/// then scan order; `log`: always the log's own; `scan_order`: the first scan's time plus
/// index / rate.
enum class TimestampMode { automatic, log, scan_order };
std::string to_string(TimestampMode mode);
/// Parses "auto", "log" or "scan-order"; std::invalid_argument otherwise.
TimestampMode timestamp_mode_from_string(const std::string& name);

struct LogOptions {
  bool strict = false;      ///< a malformed record is an error instead of a skipped warning
  double sweep_time = 0.0;  ///< s; CARMEN logs record none: beams spread over this (0: the log's
                            ///< PARAM, else simultaneous)
  std::function<void(const std::string&)> on_warning;
  BagTopics topics;  ///< bags: which topics to read (empty: detected)
  TimestampMode timestamps = TimestampMode::automatic;  ///< bags: automatic means log
  double rate = 10.0;                                   ///< Hz, scans per second in scan order
};

struct LogScan {
  Scan scan;
  std::optional<SE2> odometry;  ///< odometry pose at the scan timestamp, if the log has it
  std::string where;            ///< "file:line" (CARMEN) or "file:message N" (bag), for messages
  std::optional<SE2> pose;      ///< the pose logged with the scan (CARMEN's laser pose)
};

struct LogImu {
  double time = 0.0;      ///< s
  double yaw_rate = 0.0;  ///< rad/s
};

using LogRecord = std::variant<LogScan, LogImu>;

class LogReader {
 public:
  /// Opens a ROS1 bag (.bag), a ROS 2 bag (a rosbag2 folder, .mcap, .db3) or a CARMEN log
  /// (anything else); throws InputError naming it.
  LogReader(const std::filesystem::path& path, const LogOptions& options);
  std::optional<LogRecord> next();
  /// The next scan, skipping gyro samples.
  std::optional<LogScan> next_scan();
  /// Scans in the input (CARMEN: by reading it once through), for progress bars.
  std::size_t count_scans() const;
  std::string summary() const;  ///< what was read and skipped
  /// Why the log's timestamps were replaced by scan order, or "" when they were not.
  const std::string& timestamp_note() const { return timestamp_note_; }
  bool in_scan_order() const { return scan_order_; }

 private:
  LogScan retimed(LogScan scan);

  std::filesystem::path path_;
  bool scan_order_ = false;
  double rate_ = 10.0, first_time_ = std::nan("");
  std::size_t scans_ = 0;
  std::optional<std::size_t> scan_count_;  // known when the timestamps were checked
  std::string timestamp_note_;
  std::unique_ptr<CarmenReader> carmen_;
  std::unique_ptr<BagSource> bag_;
};

/// Whether a path names a ROS1 bag (by its extension).
bool is_bag(const std::filesystem::path& path);

}  // namespace a1slam::io

// io/log_reader.hpp — one reader for every input the runner accepts, yielding scans (with the
// odometry pose logged with them) in file order. Nothing else needs to know file formats.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "a1slam/io/carmen.hpp"

namespace a1slam::io {

struct LogOptions {
  bool strict = false;      ///< a malformed record is an error instead of a skipped warning
  double sweep_time = 0.0;  ///< s; CARMEN logs record none: beams spread over this (0: the log's PARAM, else simultaneous)
  std::function<void(const std::string&)> on_warning;
};

struct LogScan {
  Scan scan;
  std::optional<SE2> odometry;  ///< odometry pose at the scan timestamp, if the log has it
  std::string where;            ///< "file:line" of the record, for messages
};

class LogReader {
 public:
  /// Opens a CARMEN log (.log, .clf, .gz); throws InputError naming the file.
  LogReader(const std::filesystem::path& path, const LogOptions& options);
  std::optional<LogScan> next();
  /// Scans in the file, by reading it once through (for progress bars).
  static std::size_t count_scans(const std::filesystem::path& path);
  std::string summary() const;  ///< lines read, skipped, malformed

 private:
  std::filesystem::path path_;
  std::unique_ptr<CarmenReader> carmen_;
};

}  // namespace a1slam::io

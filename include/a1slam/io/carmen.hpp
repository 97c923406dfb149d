// io/carmen.hpp — CARMEN log files (.log, .clf, .log.gz): a streaming reader and a writer.
//
// Read: FLASER, RLASER (180° from -90°: 1° steps for 180/181 beams, 0.5° for 360/361),
// ROBOTLASER1 and RAWLASER1..4 (own start angle and resolution) and ODOM lines. Comments (#),
// PARAM lines and unknown message types are skipped and counted. The IPC timestamp (the field
// before the host name) is the message time. CARMEN does not record beam timing: the sweep
// time comes from a "PARAM laser_sweep_time <s>" line when present (as a1slam writes), else
// from CarmenOptions::sweep_time; beams are spread evenly over it.
#pragma once

#include <zlib.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "a1slam/scan.hpp"
#include "a1slam/se2.hpp"

namespace a1slam::io {

struct CarmenOptions {
  bool strict = false;      ///< a malformed line is an InputError instead of a warning
  double max_range = 80.0;  ///< FLASER/RLASER ranges at or above this are "no return" (m)
  double sweep_time = 0.0;  ///< s; overrides the log's PARAM laser_sweep_time when > 0
  std::function<void(const std::string&)> on_warning;  ///< gets "file:line: what is wrong"
};

struct CarmenLaser {
  std::string type;  ///< FLASER, RLASER, ROBOTLASER1, RAWLASER1..4
  Scan scan;
  std::optional<SE2> pose;      ///< the laser pose field (FLASER x y θ; ROBOTLASER1 laser pose)
  std::optional<SE2> odometry;  ///< the robot odometry pose field (FLASER odom_x ...)
  std::size_t line = 0;
};

struct CarmenOdometry {
  double timestamp = 0.0;
  SE2 pose;
  double tv = 0.0;  ///< forward velocity (m/s)
  double rv = 0.0;  ///< rotational velocity (rad/s)
  std::size_t line = 0;
};

using CarmenMessage = std::variant<CarmenLaser, CarmenOdometry>;

struct CarmenCounts {
  std::size_t lines = 0;
  std::size_t lasers = 0;
  std::size_t odometry = 0;
  std::size_t comments = 0;
  std::size_t params = 0;
  std::size_t malformed = 0;
  std::map<std::string, std::size_t> skipped;  ///< unknown message types, by name
};

class CarmenReader {
 public:
  /// Opens the file; throws InputError naming it when it cannot be opened.
  explicit CarmenReader(const std::filesystem::path& path, CarmenOptions options = {});
  ~CarmenReader();
  CarmenReader(const CarmenReader&) = delete;
  CarmenReader& operator=(const CarmenReader&) = delete;

  /// The next laser or odometry message, or nothing at the end of the file. Throws InputError
  /// for a file that is not a text log, a broken compressed stream, or (strict) a bad line.
  std::optional<CarmenMessage> next();
  const CarmenCounts& counts() const { return counts_; }
  const std::filesystem::path& path() const { return path_; }
  /// The sweep time in force (s): the one given (CarmenOptions::sweep_time), else the log's
  /// PARAM (0 too: beams at once); none when neither says.
  std::optional<double> stated_sweep_time() const;

 private:
  bool read_line(std::string* line);
  std::optional<CarmenMessage> parse(const std::string& line);
  void malformed(const std::string& what);

  std::filesystem::path path_;
  CarmenOptions options_;
  gzFile file_ = nullptr;
  CarmenCounts counts_;
  std::optional<double> logged_sweep_time_;
  std::string buffer_;  // decompressed bytes not yet split into lines
  std::size_t buffer_pos_ = 0;
};

/// Writes CARMEN logs: ROBOTLASER1 for scans (any field of view) and ODOM lines.
class CarmenWriter {
 public:
  /// Starts the text with a header; `sweep_time` (s) is recorded as PARAM laser_sweep_time.
  explicit CarmenWriter(double sweep_time);
  void add_laser(const Scan& scan, const SE2& laser_pose, const SE2& odometry_pose);
  void add_odometry(double timestamp, const SE2& pose, double tv, double rv);
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

}  // namespace a1slam::io

#include "a1slam/io/log_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

namespace a1slam::io {

namespace {

// Why these scan times cannot be the scans' times, or "" when they can. A few stamps out of
// order happen in good logs (intel has 4 of 910); a tenth is a clock that does not count.
std::string unusable_timestamps(const std::vector<double>& times) {
  if (times.size() < 3) return "";
  std::size_t stuck = 0;
  for (std::size_t i = 1; i < times.size(); ++i) stuck += times[i] > times[i - 1] ? 0 : 1;
  const double share = static_cast<double>(stuck) / static_cast<double>(times.size() - 1);
  if (share <= 0.1) return "";
  if (std::all_of(times.begin(), times.end(), [&](double t) { return t == times.front(); }))
    return fmt::format("all {} scans have the timestamp {}", times.size(), times.front());
  return fmt::format(
      "{} of {} scans ({:.0f} %) are not after the previous one (stamps coarser than the scan "
      "spacing, or wrapped)",
      stuck, times.size(), 100.0 * share);
}

std::vector<double> scan_times(const std::filesystem::path& path) {
  CarmenReader reader(path);
  std::vector<double> times;
  while (auto message = reader.next()) {
    if (const auto* laser = std::get_if<CarmenLaser>(&*message))
      times.push_back(laser->scan.timestamp);
  }
  return times;
}

}  // namespace

std::string to_string(TimestampMode mode) {
  return mode == TimestampMode::automatic ? "auto"
         : mode == TimestampMode::log     ? "log"
                                          : "scan-order";
}

TimestampMode timestamp_mode_from_string(const std::string& name) {
  for (const auto mode : {TimestampMode::automatic, TimestampMode::log, TimestampMode::scan_order})
    if (name == to_string(mode)) return mode;
  throw std::invalid_argument("'" + name + "' is not one of auto, log, scan-order");
}

bool is_bag(const std::filesystem::path& path) { return path.extension() == ".bag"; }

LogReader::LogReader(const std::filesystem::path& path, const LogOptions& options)
    : path_(path), rate_(options.rate) {
  if (!(options.rate > 0.0) || !std::isfinite(options.rate))
    throw std::invalid_argument(
        fmt::format("the scan rate must be a positive number of Hz, not {}", options.rate));
  scan_order_ = options.timestamps == TimestampMode::scan_order;
  if (is_bag(path)) {
    bag_ = std::make_unique<BagReader>(path, options.topics);
    return;
  }
  if (is_ros2_bag(path)) {
    bag_ = std::make_unique<Ros2BagReader>(path, options.topics);
    return;
  }
  CarmenOptions carmen;
  carmen.strict = options.strict;
  carmen.sweep_time = options.sweep_time;
  carmen.on_warning = options.on_warning;
  carmen_ = std::make_unique<CarmenReader>(path, carmen);
  if (options.timestamps == TimestampMode::automatic) {
    const std::vector<double> times = scan_times(path);
    scan_count_ = times.size();
    const std::string why = unusable_timestamps(times);
    if (!why.empty()) {
      scan_order_ = true;
      timestamp_note_ = fmt::format(
          "{}: {}: taking the scans in order at {:g} Hz instead (--rate to set the rate, "
          "--timestamps log to keep the stamps)",
          path.string(), why, rate_);
    }
  }
}

namespace {

// Every input in single precision, as laser drivers publish scans (sensor_msgs/LaserScan has
// float32 fields): a run's CARMEN log and its bag are then the same input to the bit.
Scan in_single_precision(const Scan& scan) {
  // Through a volatile float: GCC 12's SLP vectoriser (-O3) drops the narrowing of the last
  // two of these six fields, keeping the doubles (reproduced in a ten-line program).
  const auto single = [](double v) {
    const volatile float narrowed = static_cast<float>(v);
    return static_cast<double>(narrowed);
  };
  ScanMetadata m;
  m.angle_min = single(scan.metadata.angle_min);
  m.angle_increment = single(scan.metadata.angle_increment);
  m.range_min = single(scan.metadata.range_min);
  m.range_max = single(scan.metadata.range_max);
  m.scan_time = single(scan.metadata.scan_time);
  m.time_increment = single(scan.metadata.time_increment);
  m.timing_stated = scan.metadata.timing_stated;
  std::vector<double> ranges(scan.ranges.size());
  std::transform(scan.ranges.begin(), scan.ranges.end(), ranges.begin(), single);
  Scan out = Scan::uniform(scan.timestamp, m, std::move(ranges));
  out.intensities.resize(scan.intensities.size());
  std::transform(scan.intensities.begin(), scan.intensities.end(), out.intensities.begin(), single);
  return out;
}

}  // namespace

LogScan LogReader::retimed(LogScan scan) {
  scan.scan = in_single_precision(scan.scan);
  if (!scan_order_) return scan;
  if (std::isnan(first_time_))
    first_time_ = std::isfinite(scan.scan.timestamp) ? scan.scan.timestamp : 0.0;
  scan.scan.timestamp = first_time_ + static_cast<double>(scans_++) / rate_;
  return scan;
}

std::optional<LogRecord> LogReader::next() {
  if (bag_) {
    auto record = bag_->next();
    if (!record) return std::nullopt;
    if (auto* imu = std::get_if<BagImu>(&*record)) return LogImu{imu->time, imu->yaw_rate};
    auto& scan = std::get<BagScan>(*record);
    return retimed(LogScan{std::move(scan.scan), scan.odometry,
                           fmt::format("{}:message {}", path_.string(), scan.index), std::nullopt});
  }
  while (auto message = carmen_->next()) {
    if (auto* laser = std::get_if<CarmenLaser>(&*message)) {
      return retimed(LogScan{std::move(laser->scan), laser->odometry,
                             fmt::format("{}:{}", path_.string(), laser->line), laser->pose});
    }
  }
  return std::nullopt;
}

std::optional<LogScan> LogReader::next_scan() {
  while (auto record = next()) {
    if (auto* scan = std::get_if<LogScan>(&*record)) return std::move(*scan);
  }
  return std::nullopt;
}

std::size_t LogReader::count_scans() const {
  if (bag_) return bag_->scan_count();
  if (scan_count_) return *scan_count_;
  CarmenReader reader(path_);
  while (reader.next()) {
  }
  return reader.counts().lasers;
}

std::string LogReader::summary() const {
  if (bag_) return bag_->describe();
  const auto& c = carmen_->counts();
  std::size_t skipped = 0;
  for (const auto& [name, n] : c.skipped) skipped += n;
  return fmt::format("{} lines, {} scans, {} odometry, {} other, {} malformed{}", c.lines, c.lasers,
                     c.odometry, skipped, c.malformed,
                     scan_order_ ? fmt::format("; timed in scan order at {:g} Hz", rate_) : "");
}

}  // namespace a1slam::io

#include "a1slam/io/log_reader.hpp"

#include <fmt/format.h>

namespace a1slam::io {

bool is_bag(const std::filesystem::path& path) { return path.extension() == ".bag"; }

LogReader::LogReader(const std::filesystem::path& path, const LogOptions& options) : path_(path) {
  if (is_bag(path)) {
    bag_ = std::make_unique<BagReader>(path, options.topics);
    return;
  }
  CarmenOptions carmen;
  carmen.strict = options.strict;
  carmen.sweep_time = options.sweep_time;
  carmen.on_warning = options.on_warning;
  carmen_ = std::make_unique<CarmenReader>(path, carmen);
}

std::optional<LogRecord> LogReader::next() {
  if (bag_) {
    auto record = bag_->next();
    if (!record) return std::nullopt;
    if (auto* imu = std::get_if<BagImu>(&*record)) return LogImu{imu->time, imu->yaw_rate};
    auto& scan = std::get<BagScan>(*record);
    return LogScan{std::move(scan.scan), scan.odometry,
                   fmt::format("{}:message {}", path_.string(), scan.index)};
  }
  while (auto message = carmen_->next()) {
    if (auto* laser = std::get_if<CarmenLaser>(&*message)) {
      return LogScan{std::move(laser->scan), laser->odometry,
                     fmt::format("{}:{}", path_.string(), laser->line)};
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
  CarmenReader reader(path_);
  while (reader.next()) {
  }
  return reader.counts().lasers;
}

std::string LogReader::summary() const {
  if (bag_) {
    const BagTopics t = bag_->topics();
    return fmt::format("bag: scans on {}, gyro on {}, odometry on {}", t.scan,
                       t.imu.empty() ? "-" : t.imu, t.odometry.empty() ? "-" : t.odometry);
  }
  const auto& c = carmen_->counts();
  std::size_t skipped = 0;
  for (const auto& [name, n] : c.skipped) skipped += n;
  return fmt::format("{} lines, {} scans, {} odometry, {} other, {} malformed", c.lines, c.lasers,
                     c.odometry, skipped, c.malformed);
}

}  // namespace a1slam::io

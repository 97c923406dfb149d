#include "a1slam/io/log_reader.hpp"

#include <fmt/format.h>

namespace a1slam::io {

LogReader::LogReader(const std::filesystem::path& path, const LogOptions& options) : path_(path) {
  CarmenOptions carmen;
  carmen.strict = options.strict;
  carmen.sweep_time = options.sweep_time;
  carmen.on_warning = options.on_warning;
  carmen_ = std::make_unique<CarmenReader>(path, carmen);
}

std::optional<LogScan> LogReader::next() {
  while (auto message = carmen_->next()) {
    if (auto* laser = std::get_if<CarmenLaser>(&*message)) {
      return LogScan{std::move(laser->scan), laser->odometry, fmt::format("{}:{}", path_.string(), laser->line)};
    }
  }
  return std::nullopt;
}

std::size_t LogReader::count_scans(const std::filesystem::path& path) {
  CarmenReader reader(path);
  while (reader.next()) {
  }
  return reader.counts().lasers;
}

std::string LogReader::summary() const {
  const auto& c = carmen_->counts();
  std::size_t skipped = 0;
  for (const auto& [name, n] : c.skipped) skipped += n;
  return fmt::format("{} lines, {} scans, {} odometry, {} other, {} malformed", c.lines, c.lasers, c.odometry,
                     skipped, c.malformed);
}

}  // namespace a1slam::io

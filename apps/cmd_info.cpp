// a1slam info LOG: what a log holds (scans, beams, duration, rate, odometry).
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <vector>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/carmen.hpp"
#include "a1slam/io/ros2_bag.hpp"
#include "a1slam/io/ros2_messages.hpp"
#include "commands.hpp"

namespace a1slam::app {

namespace {

struct InfoOptions {
  std::string path;
  bool strict = false;
};

// What a1slam reads of a ROS 2 bag's topic.
std::string use_of(const io::Ros2Topic& topic) {
  const std::string t = io::canonical_ros2_type(topic.type);
  if (t == io::ros2_types::kLaserScan) return "scans";
  if (t == io::ros2_types::kImu) return "gyro";
  if (t == io::ros2_types::kOdometry) return "odometry";
  if (t == io::ros2_types::kTf && topic.name == "/tf_static") return "laser mount";
  return "-";
}

int run_ros2_info(const std::string& path) {
  const io::Ros2BagContents bag = io::inspect_ros2_bag(path);
  fmt::print("file:          {}\n", path);
  fmt::print("format:        rosbag2, {} storage, {} file{}{}\n", bag.storage, bag.files.size(),
             bag.files.size() == 1 ? "" : "s",
             bag.metadata_version > 0
                 ? fmt::format(", metadata.yaml version {}", bag.metadata_version)
                 : std::string(", no metadata.yaml"));
  for (std::size_t i = 0; i < bag.files.size(); ++i)
    fmt::print("  {}: {}\n", bag.files[i].filename().string(), bag.file_descriptions[i]);
  if (bag.messages > 0) {
    fmt::print("messages:      {}, log time {:.3f} .. {:.3f} s, duration {:.1f} s\n", bag.messages,
               static_cast<double>(bag.start_ns) * 1e-9, static_cast<double>(bag.end_ns) * 1e-9,
               static_cast<double>(bag.end_ns - bag.start_ns) * 1e-9);
  } else {
    fmt::print("messages:      0\n");
  }
  std::size_t name_width = 5, type_width = 4;
  for (const auto& t : bag.topics) {
    name_width = std::max(name_width, t.name.size());
    type_width = std::max(type_width, t.type.size());
  }
  fmt::print("topics:        {}\n", bag.topics.size());
  fmt::print("  {:<{}}  {:<{}}  {:<12}  {:>8}  {}\n", "topic", name_width, "type", type_width,
             "format", "messages", "read as");
  for (const auto& t : bag.topics)
    fmt::print("  {:<{}}  {:<{}}  {:<12}  {:>8}  {}\n", t.name, name_width, t.type, type_width,
               t.serialization_format, t.message_count, use_of(t));
  for (const auto& w : bag.warnings) fmt::print("warning:       {}\n", w);
  return 0;
}

int run_info(const InfoOptions& options) {
  if (io::is_ros2_bag(options.path)) return run_ros2_info(options.path);
  std::size_t warnings = 0;
  io::CarmenOptions reader_options;
  reader_options.strict = options.strict;
  reader_options.on_warning = [&](const std::string& message) {
    if (++warnings <= 5) fmt::print(stderr, "warning: {}\n", message);
  };
  io::CarmenReader reader(options.path, reader_options);
  std::size_t scans = 0, backwards = 0, scans_with_odometry = 0, valid_beams = 0, beams = 0,
              untimed_full_turns = 0;
  std::set<std::size_t> beam_counts;
  std::set<std::string> laser_types;
  std::vector<double> gaps;
  double first = 0.0, last = 0.0;
  while (auto message = reader.next()) {
    const auto* laser = std::get_if<io::CarmenLaser>(&*message);
    if (laser == nullptr) continue;
    const Scan& scan = laser->scan;
    if (scans == 0) first = scan.timestamp;
    if (scans > 0) {
      if (scan.timestamp <= last)
        ++backwards;
      else
        gaps.push_back(scan.timestamp - last);
    }
    last = scans == 0 || scan.timestamp > last ? scan.timestamp : last;
    ++scans;
    beam_counts.insert(scan.size());
    laser_types.insert(laser->type);
    beams += scan.size();
    for (std::size_t i = 0; i < scan.size(); ++i) valid_beams += scan.beam_valid(i) ? 1 : 0;
    if (laser->odometry) ++scans_with_odometry;
    if (scan.needs_sweep_time()) ++untimed_full_turns;
  }
  const auto& counts = reader.counts();
  if (scans == 0) {
    throw io::InputError(options.path + ": no laser scans found (" + std::to_string(counts.lines) +
                         " lines read)");
  }
  std::string types, sizes;
  for (const auto& t : laser_types) types += (types.empty() ? "" : ", ") + t;
  for (const auto n : beam_counts) sizes += (sizes.empty() ? "" : ", ") + std::to_string(n);
  double median_gap = 0.0;
  if (!gaps.empty()) {
    std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
    median_gap = gaps[gaps.size() / 2];
  }
  const double duration = last - first;
  fmt::print("file:          {}\n", options.path);
  fmt::print("scans:         {} ({})\n", scans, types);
  fmt::print("beams:         {} per scan, {:.1f} % valid\n", sizes,
             100.0 * static_cast<double>(valid_beams) /
                 static_cast<double>(std::max<std::size_t>(beams, 1)));
  fmt::print("time:          {:.3f} .. {:.3f} s, duration {:.1f} s\n", first, last, duration);
  if (duration > 0.0) {
    fmt::print("rate:          {:.2f} Hz mean, median gap {:.3f} s\n",
               static_cast<double>(scans - 1) / duration, median_gap);
  } else {
    fmt::print("rate:          unknown (timestamps do not advance)\n");
  }
  if (backwards > 0) fmt::print("timestamps:    {} scans not after the previous one\n", backwards);
  fmt::print("odometry:      {} ODOM lines, odometry pose on {} of {} scans\n", counts.odometry,
             scans_with_odometry, scans);
  std::string sweep = "not recorded (beams taken as simultaneous)";
  const std::optional<double> stated = reader.stated_sweep_time();
  if (stated && *stated > 0.0) {
    sweep = fmt::format("{:.4f} s", *stated);
  } else if (stated) {
    sweep = "0 s: the log says its beams are simultaneous (PARAM laser_sweep_time 0)";
  } else if (untimed_full_turns > 0) {
    sweep = fmt::format(
        "not recorded; {} scans cover 360 degrees (a rotating scanner): run deskews them over "
        "the median scan period, {:.4f} s",
        untimed_full_turns, median_gap);
  }
  fmt::print("sweep time:    {}\n", sweep);
  std::string skipped;
  for (const auto& [name, n] : counts.skipped) skipped += fmt::format(", {} {}", n, name);
  fmt::print("other lines:   {} comments, {} PARAM{}, {} malformed\n", counts.comments,
             counts.params, skipped, counts.malformed);
  return 0;
}

}  // namespace

Command add_info_command(CLI::App& parent) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* sub =
      parent.add_subcommand("info",
                            "Summarise a log (scans, beams, duration, rate, odometry) or list a "
                            "ROS 2 bag's topics");
  sub->add_option("log", options->path,
                  "CARMEN log (.log, .clf, .log.gz), or ROS 2 bag (rosbag2 folder, .mcap, .db3)")
      ->required();
  sub->add_flag("--strict", options->strict,
                "Treat a malformed line as an error instead of skipping it");
  return {sub, [options] { return run_info(*options); }};
}

}  // namespace a1slam::app

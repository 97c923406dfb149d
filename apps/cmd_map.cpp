// a1slam map LOG TRAJECTORY -o DIR: an occupancy grid from a log's scans placed at the poses
// of a trajectory (a saved run's, or a reference's), with map_server files and a picture.
#include <fmt/core.h>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/map_files.hpp"
#include "a1slam/io/run_outputs.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/preprocess.hpp"
#include "commands.hpp"

namespace a1slam::app {

namespace {

struct MapOptions {
  std::string log, trajectory, output, config_file, ground_truth;
  std::vector<std::string> assignments;
  double max_dt = 0.05;
};

int run_map(const MapOptions& o) {
  SlamConfig config;
  if (!o.config_file.empty()) io::load_config(o.config_file, &config);
  for (const auto& a : o.assignments) io::set_config_value(a, &config);
  config.validate();
  const Trajectory trajectory = io::read_trajectory(o.trajectory);
  io::LogReader reader(o.log, io::LogOptions{});
  std::vector<MapKeyframe> keyframes;
  std::size_t scans = 0;
  while (auto record = reader.next_scan()) {
    ++scans;
    const double t = record->scan.timestamp;
    const auto pose = trajectory.interpolate(t);
    if (!pose) continue;
    // Deskew with the trajectory's own motion over the sweep, when it covers the sweep.
    SweepMotion motion;
    const double sweep = record->scan.sweep_duration();
    if (const auto end = trajectory.interpolate(t + sweep); end && sweep > 0.0)
      motion.twist = pose->between(*end).log() / sweep;
    const auto points = deskewed_points(record->scan, motion, config.preprocess.range_min,
                                        config.preprocess.range_max);
    keyframes.push_back(
        {*pose, std::make_shared<const MapScan>(make_map_scan(record->scan, points))});
  }
  if (keyframes.empty()) {
    throw io::InputError(fmt::format("{}: none of its {} scans falls within the time span of {}",
                                     o.log, scans, o.trajectory));
  }
  LeftOut left_out;
  const OccupancyGrid grid = build_grid(keyframes, config.map, &left_out);
  if (left_out.count > 0) {
    fmt::print(stderr, "warning: {} scans left out of the map: {}\n", left_out.count,
               left_out.reason);
  }
  if (grid.empty()) throw io::InputError("no map: " + left_out.reason);
  std::vector<io::Curve> curves;
  if (!o.ground_truth.empty())
    curves.push_back({io::read_trajectory(o.ground_truth), {0.95, 0.55, 0.1}, "ground truth", 3.0});
  curves.push_back(
      {trajectory, {0.1, 0.35, 0.95}, std::filesystem::path(o.trajectory).filename().string()});
  std::filesystem::create_directories(o.output);
  io::write_map_outputs(o.output, grid, curves);
  fmt::print(
      "map of {} scans ({} x {} cells at {} m) written to {}/{{map.pgm, map.yaml, map.png}}\n",
      keyframes.size(), grid.width(), grid.height(), config.map.resolution, o.output);
  return 0;
}

}  // namespace

Command add_map_command(CLI::App& parent) {
  auto o = std::make_shared<MapOptions>();
  CLI::App* sub =
      parent.add_subcommand("map", "Occupancy grid from a log's scans at a trajectory's poses");
  sub->add_option("log", o->log, "Log with the scans (CARMEN)")->required();
  sub->add_option("trajectory", o->trajectory,
                  "Poses for the scans (TUM, e.g. a run's trajectory.tum, or a CARMEN log)")
      ->required();
  sub->add_option("-o,--output", o->output, "Output directory")->required();
  sub->add_option("-c,--config", o->config_file, "YAML config (the map.* settings apply)");
  sub->add_option("--set", o->assignments, "Override one setting, e.g. map.resolution=0.1")
      ->allow_extra_args(false);  // one value per --set: a LOG after it stays the LOG
  sub->add_option("--ground-truth", o->ground_truth, "Also draw this trajectory (TUM or CARMEN)");
  return {sub, [o] { return run_map(*o); }};
}

}  // namespace a1slam::app

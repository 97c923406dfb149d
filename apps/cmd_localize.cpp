// a1slam localize LOG (--session FILE | --map map.yaml) -o DIR: localization in a saved map,
// which stays as it is. Each scan is registered against the saved keyframes near its predicted
// pose; an unknown start, or tracking lost (a kidnapping), is searched for in the whole map.
#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/map_files.hpp"
#include "a1slam/io/run_outputs.hpp"
#include "a1slam/io/session.hpp"
#include "a1slam/localizer.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "stop_signals.hpp"

namespace a1slam::app {

namespace {

struct LocalizeOptions {
  std::string log, output, session, map, config_file, initial_pose;
  std::vector<std::string> assignments;
  double view_spacing = 1.0;
  bool odometry = false, quiet = false;
};

// The map and the settings: a session's own config (the one it was mapped with), or the
// defaults for a map_server map; -c and --set on top.
LocalizationMap load_map(const LocalizeOptions& o, SlamConfig* config) {
  if (!o.session.empty()) {
    const io::SessionMap session = io::read_session_map(o.session);
    *config = session.config;
    return LocalizationMap::from_keyframes(session.keyframes);
  }
  const io::MapServerMap grid = io::read_map_server(o.map);
  return LocalizationMap::from_grid(io::occupancy_image(grid), o.view_spacing,
                                    config->preprocess.range_max);
}

int run_localize(const LocalizeOptions& o) {
  if (o.session.empty() == o.map.empty())
    throw std::invalid_argument("localize needs a map: give one of --session or --map");
  refuse_output_holding(o.session.empty() ? o.map : o.session, o.output);
  SlamConfig config;
  LocalizationMap map = load_map(o, &config);
  if (!o.config_file.empty()) io::load_config(o.config_file, &config);
  for (const auto& a : o.assignments) io::set_config_value(a, &config);
  if (o.odometry) config.motion.use_odometry = true;
  config.validate();
  if (map.size() == 0) {
    throw io::InputError((o.session.empty() ? o.map : o.session) +
                         ": holds no keyframe (or free space with walls in view) to localize in");
  }
  std::optional<SE2> initial;
  if (!o.initial_pose.empty()) initial = pose_in_map(o.initial_pose);
  const std::size_t keyframes = map.size();
  Localizer localizer(std::move(map), config, initial);
  io::prepare_output_dir(o.output, false);
  io::LogReader reader(o.log, io::LogOptions{});
  StopSignals signals([] {});
  const bool tty = ::isatty(STDERR_FILENO) != 0 && !o.quiet;
  Progress progress(tty ? reader.count_scans() : 0, tty);
  std::vector<LocalizationResult> results;
  const auto start = std::chrono::steady_clock::now();
  double first = 0.0, last = 0.0;
  while (signals.received() == 0) {
    auto record = reader.next_scan();
    if (!record) break;
    if (results.empty()) first = record->scan.timestamp;
    last = record->scan.timestamp;
    results.push_back(localizer.add_scan(record->scan, record->odometry));
    progress.update(results.size());
  }
  progress.finish();
  io::LocalizationInfo info;
  info.input = o.log;
  info.map = o.session.empty() ? o.map : o.session;
  info.log_duration = last - first;
  info.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  info.interrupted = signals.received() != 0;
  io::write_localization_outputs(o.output, localizer, results, info, config);
  const LocalizationStats& s = localizer.stats();
  if (!o.quiet) {
    fmt::print(
        "{} scans localized in {} keyframes of {}: {} tracked, {} found by a whole-map search, {} "
        "on the motion model alone, {} lost; {} relocalizations after tracking was lost\n",
        s.scans, keyframes, info.map, s.tracked, s.found, s.predicted, s.lost, s.relocalized);
    if (s.skipped > 0)
      fmt::print("{} scans skipped: not after the scan before them in time\n", s.skipped);
    fmt::print("{:.2f} ms per scan, {:.0f}x real time\n",
               s.scans > 0 ? 1000.0 * info.wall_time / static_cast<double>(s.scans) : 0.0,
               info.wall_time > 0.0 ? info.log_duration / info.wall_time : 0.0);
    fmt::print("wrote {}/{{trajectory.tum, localization.tsv, stats.json}}\n", o.output);
  }
  if (info.interrupted) return StopSignals::exit_code(signals.received());
  return s.scans > 0 && s.lost == s.scans ? 2 : 0;
}

}  // namespace

Command add_localize_command(CLI::App& parent) {
  auto o = std::make_shared<LocalizeOptions>();
  CLI::App* sub = parent.add_subcommand(
      "localize", "Localize a log's scans in a saved map (a session, or a map_server map)");
  sub->add_option("log", o->log, "Log with the scans (CARMEN, ROS1 or ROS 2 bag)")->required();
  sub->add_option("-o,--output", o->output, "Output directory")->required();
  sub->add_option("--session", o->session,
                  "The map as a run's session file (DIR/session.a1s of a1slam run)");
  sub->add_option("--map", o->map,
                  "The map as a map_server YAML (map.yaml, of a1slam or any other SLAM system)");
  sub->add_option("--initial-pose", o->initial_pose,
                  "First pose in the map as x,y,theta_deg (default: searched for in the whole "
                  "map)");
  sub->add_option("--view-spacing", o->view_spacing,
                  "m between the views rendered from a --map's free space as keyframes")
      ->check(number_at_least(0.0, true));
  sub->add_option("-c,--config", o->config_file,
                  "YAML config on top of the session's (localization.* and the front end's)");
  sub->add_option("--set", o->assignments, "Override one setting, e.g. localization.lost_after=5")
      ->allow_extra_args(false);
  sub->add_flag("--odometry", o->odometry, "Predict from the log's odometry");
  sub->add_flag("-q,--quiet", o->quiet, "No progress or summary");
  return {sub, [o] { return run_localize(*o); }};
}

}  // namespace a1slam::app

// a1slam run LOG -o DIR: SLAM over a whole log, writing trajectories, graph and statistics.
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/run_outputs.hpp"
#include "a1slam/io/session.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/io/tum.hpp"
#include "a1slam/localizer.hpp"
#include "a1slam/pipeline.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "stop_signals.hpp"

namespace a1slam::app {

namespace {

// Checkpoints every `every` seconds of data, at most one per second of work: a run faster than
// real time loses at most that much when killed, and one that ends within a second writes
// none before its outputs (a checkpoint cost the A1 presets 6 % of their run). While a
// checkpoint takes longer than 2 % of the wall time since the last, they wait, so that a long
// run's growing files never cost much (the writes' own time is what is measured: the
// kernel's writeback comes on top).
class Checkpoints {
 public:
  explicit Checkpoints(double every) : every_(every) {}
  bool due(double data_time) {
    if (every_ <= 0.0) return false;
    if (std::isnan(last_data_)) last_data_ = data_time;
    constexpr double kMinWallSeconds = 1.0, kWallShare = 0.02;
    return data_time - last_data_ >= every_ &&
           seconds_since(last_wall_) >= std::max(kMinWallSeconds, last_cost_ / kWallShare);
  }
  void write(const std::filesystem::path& dir, const Pipeline& pipeline, const std::string& input) {
    const auto start = std::chrono::steady_clock::now();
    io::write_checkpoint(dir, pipeline, input);
    last_cost_ = seconds_since(start);
    last_wall_ = std::chrono::steady_clock::now();
    last_data_ = pipeline.online_trajectory().end_time();
  }

 private:
  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }
  double every_, last_cost_ = 0.0;
  double last_data_ = std::nan("");  // the first scan's time until the first checkpoint
  std::chrono::steady_clock::time_point last_wall_ = std::chrono::steady_clock::now();
};

struct RunOptions {
  std::string input, output, config_file, imu_file, initial_pose, ground_truth, save_session,
      session;
  io::BagTopics topics;
  bool bag_imu = false;
  std::vector<std::string> assignments;
  bool dump_config = false, odometry = false, strict = false, verbose = false, quiet = false,
       no_clobber = false, resume = false;
  int threads = 0;
  double sweep_time = 0.0;
  std::size_t max_scans = 0;
  double checkpoint_every = 5.0;
  std::string timestamps = "auto";
  double rate = 10.0;
};

// Inputs that were asked for but could not (all) help: the run is right, the inputs are not.
void warn_about_inputs(const std::vector<sim::ImuSample>& imu, const Trajectory& scans,
                       const PipelineStats& stats) {
  if (!imu.empty() && (imu.back().time < scans.start_time() || imu.front().time > scans.end_time()))
    fmt::print(stderr,
               "warning: the gyro samples ({:.3f} to {:.3f} s) do not overlap the scans ({:.3f} "
               "to {:.3f} s): prediction ran without them\n",
               imu.front().time, imu.back().time, scans.start_time(), scans.end_time());
  if (stats.odometry_jumps > 0)
    fmt::print(stderr,
               "warning: {} odometry steps faster than motion.odometry_max_speed or "
               "odometry_max_turn_rate_deg: taken as jumps and not used\n",
               stats.odometry_jumps);
  if (stats.imu_ignored > 0)
    fmt::print(stderr,
               "warning: {} gyro samples ignored (not finite, out of time order, or beyond {} "
               "rad/s)\n",
               stats.imu_ignored, MotionModel::kMaxYawRate);
}

// The settings: the defaults, or a continued session's own; -c, --set and the options on top.
SlamConfig build_config(const RunOptions& o, SlamConfig config) {
  if (!o.config_file.empty()) io::load_config(o.config_file, &config);
  for (const auto& a : o.assignments) io::set_config_value(a, &config);
  if (o.threads > 0) config.threads = o.threads;
  if (o.odometry) config.motion.use_odometry = true;
  if (!o.imu_file.empty() || o.bag_imu) config.motion.use_imu = true;
  if (!o.initial_pose.empty() && o.session.empty()) {  // a session's first pose is its own
    const auto [x, y, theta_deg] = parse_initial_pose(o.initial_pose);
    config.prior.x = x, config.prior.y = y, config.prior.theta_deg = theta_deg;
  }
  config.validate();
  return config;
}

// The first setting two --dump-config texts give differently, as "section.key: a, here b";
// "" when they agree.
std::string first_difference(const std::string& had, const std::string& wanted) {
  std::istringstream a(had), b(wanted);
  std::string line_a, line_b, section;
  const auto setting = [](const std::string& line) {
    const std::string text = line.substr(0, line.find('#'));
    const std::size_t first = text.find_first_not_of(' ');
    return first == std::string::npos ? text
                                      : text.substr(first, text.find_last_not_of(' ') + 1 - first);
  };
  while (std::getline(a, line_a) && std::getline(b, line_b)) {
    if (!line_a.empty() && line_a[0] != ' ' && line_a.back() == ':')
      section = line_a.substr(0, line_a.size() - 1) + ".";
    if (line_a != line_b) return section + setting(line_a) + " (here " + setting(line_b) + ")";
  }
  return "";
}

// The run to go on from (--resume): its session, checked against this command's input (an
// absolute path) and settings, which must be the run's own.
io::Session session_to_resume(const RunOptions& o, const std::string& input,
                              const SlamConfig& config) {
  const std::filesystem::path file = std::filesystem::path(o.output) / io::kSessionFile;
  if (!std::filesystem::exists(file)) {
    throw io::InputError(o.output + ": no " + io::kSessionFile +
                         " to resume from (checkpoints write it; --checkpoint-every 0 does not)");
  }
  io::Session session = io::read_session(file);
  if (session.input != input) {
    throw io::InputError(file.string() + ": the run read " + session.input + ", not " + input +
                         ": --resume goes on with the same input");
  }
  SlamConfig saved = session.config;
  saved.threads = config.threads;  // the thread count does not change the results
  if (const std::string differs = first_difference(io::dump_config(saved), io::dump_config(config));
      !differs.empty()) {
    throw io::InputError(file.string() +
                         ": the run's settings differ from this command's: " + differs +
                         "; give --resume the options the run had (-c, --set, --odometry, "
                         "--imu, --initial-pose)");
  }
  session.config = saved;
  return session;
}

// A continued session (--session), read before anything is written: never from the output
// directory, whose outputs replace it.
std::optional<io::Session> session_to_continue(const RunOptions& o) {
  if (o.session.empty()) return std::nullopt;
  if (o.resume)
    throw std::invalid_argument(
        "--session starts a continued session and --resume goes on with one: give one");
  refuse_output_holding(o.session, o.output);
  return io::read_session(o.session);
}

// Where a continued session's first scan lies in its map: at --initial-pose, or found by a
// search of the whole map. The scans before are not used.
class SessionStart {
 public:
  SessionStart(const Pipeline& pipeline, const SlamConfig& config, const std::string& pose)
      : localizer_(LocalizationMap::from_keyframes(pipeline.map_keyframes()), config,
                   pose.empty() ? std::nullopt : std::optional<SE2>(pose_in_map(pose))) {}
  /// Whether `scan` was placed: the pipeline's new session then begins there.
  bool place(const Scan& scan, const std::optional<SE2>& odometry, Pipeline* pipeline) {
    const LocalizationResult where = localizer_.add_scan(scan, odometry);
    if (where.status != LocalizationStatus::tracked && where.status != LocalizationStatus::found) {
      ++unplaced_;
      return false;
    }
    pipeline->begin_session(where.pose);
    placed_ = where;
    return true;
  }
  std::size_t unplaced() const { return unplaced_; }
  const std::optional<LocalizationResult>& placed() const { return placed_; }
  std::size_t searches() const { return localizer_.stats().searches; }

 private:
  Localizer localizer_;
  std::size_t unplaced_ = 0;
  std::optional<LocalizationResult> placed_;
};

int run(const RunOptions& o) {
  std::optional<io::Session> continued = session_to_continue(o);
  const SlamConfig config = build_config(o, continued ? continued->config : SlamConfig{});
  if (o.dump_config) {
    fmt::print("{}", io::dump_config(config));
    return 0;
  }
  if (o.input.empty() || o.output.empty())
    throw std::invalid_argument("run needs a LOG and -o DIR (see --help)");
  const std::vector<sim::ImuSample> imu =
      o.imu_file.empty() ? std::vector<sim::ImuSample>{} : io::read_imu_csv(o.imu_file);
  io::RunInfo info;
  // Read before the run: a bad reference must not cost a finished run its outputs.
  if (!o.ground_truth.empty()) {
    info.ground_truth = io::read_trajectory(o.ground_truth, o.rate);
    info.ground_truth_name = o.ground_truth;
  }
  std::size_t warnings = 0;
  io::LogOptions log_options;
  log_options.strict = o.strict;
  log_options.sweep_time = o.sweep_time;
  log_options.topics = o.topics;
  log_options.timestamps = io::timestamp_mode_from_string(o.timestamps);
  log_options.rate = o.rate;
  log_options.on_warning = [&](const std::string& w) {
    if (++warnings <= 10 || o.verbose) fmt::print(stderr, "warning: {}\n", w);
    if (warnings == 11 && !o.verbose)
      fmt::print(stderr, "warning: more malformed lines; --verbose shows all\n");
  };
  io::LogReader reader(o.input, log_options);
  if (reader.in_scan_order() && (!imu.empty() || o.bag_imu)) {
    throw io::InputError(o.input + ": the scans are timed in scan order (" + o.timestamps +
                         "), but a gyro needs their own times");
  }
  if (!reader.timestamp_note().empty())
    fmt::print(stderr, "warning: {}\n", reader.timestamp_note());
  const std::filesystem::path out(o.output);
  const std::string input = std::filesystem::absolute(o.input).lexically_normal().string();
  std::unique_ptr<Pipeline> owned;
  std::unique_ptr<SessionStart> start_of_session;
  if (o.resume) {
    owned = io::restore_pipeline(session_to_resume(o, input, config), o.output);
  } else if (continued) {
    continued->config = config;
    owned = io::restore_pipeline(std::move(*continued), o.session);
    start_of_session = std::make_unique<SessionStart>(*owned, config, o.initial_pose);
    io::prepare_output_dir(out, o.no_clobber);
  } else {
    io::prepare_output_dir(out, o.no_clobber);
    owned = std::make_unique<Pipeline>(config);
  }
  Pipeline& pipeline = *owned;
  std::atomic<bool> reading_done = false;
  // Before the map builder's thread, so that the signals reach only the watcher.
  StopSignals signals([&] {
    if (reading_done) io::write_tum(out / "online.tum", pipeline.online_trajectory());
  });
  MapBuilder map_builder(config.map);  // keeps the map current on its own thread
  const bool tty = ::isatty(STDERR_FILENO) != 0 && !o.quiet;
  Progress progress(tty ? reader.count_scans() : 0, tty);
  const auto start = std::chrono::steady_clock::now();
  Checkpoints checkpoints(o.checkpoint_every);
  std::size_t next_imu = 0, rejected_shown = 0;
  // Resuming: the scans the run had read (and the gyro samples up to them) are passed over.
  const std::size_t already_read = o.resume ? pipeline.stats().scans : 0;
  for (std::size_t skipped = 0; skipped < already_read;) {
    auto next = reader.next();
    if (!next) throw io::InputError(o.input + ": ends before the resumed run's last scan");
    if (const auto* record = std::get_if<io::LogScan>(&*next)) {
      const double sweep_end = record->scan.timestamp + record->scan.sweep_duration();
      while (next_imu < imu.size() && imu[next_imu].time <= sweep_end) ++next_imu;
      ++skipped;
    }
  }
  while (signals.received() == 0 && (o.max_scans == 0 || pipeline.stats().scans < o.max_scans)) {
    auto next = reader.next();
    if (!next) break;
    if (const auto* gyro =
            std::get_if<io::LogImu>(&*next)) {  // a bag's own gyro, in recording order
      if (o.bag_imu) pipeline.add_imu(gyro->time, gyro->yaw_rate);
      continue;
    }
    auto* record = &std::get<io::LogScan>(*next);
    // The gyro up to the end of this sweep is what a live system has when the scan arrives.
    const double sweep_end = record->scan.timestamp + record->scan.sweep_duration();
    for (; next_imu < imu.size() && imu[next_imu].time <= sweep_end; ++next_imu) {
      pipeline.add_imu(imu[next_imu].time, imu[next_imu].yaw_rate);
    }
    if (start_of_session && !start_of_session->placed() &&
        !start_of_session->place(record->scan, record->odometry, &pipeline)) {
      progress.update(start_of_session->unplaced());
      continue;
    }
    const ScanResult r = pipeline.add_scan(record->scan, record->odometry);
    if (!r.accepted && (o.verbose || ++rejected_shown <= 5)) {
      progress.clear();
      fmt::print(stderr, "skipped scan at {}: {}\n", record->where, r.rejection_detail);
    }
    progress.update(pipeline.stats().scans + (start_of_session ? start_of_session->unplaced() : 0));
    if (r.accepted && checkpoints.due(record->scan.timestamp)) {
      checkpoints.write(out, pipeline, input);
      map_builder.submit(pipeline.map_keyframes());
    }
  }
  reading_done = true;
  progress.finish();
  if (start_of_session && !start_of_session->placed()) {
    throw io::InputError(fmt::format(
        "{}: none of its {} scans could be placed in the map of {} ({} whole-map searches found "
        "nothing certain); give --initial-pose x,y,theta_deg",
        o.input, start_of_session->unplaced(), o.session, start_of_session->searches()));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const PipelineStats& stats = pipeline.stats();
  std::string reasons;
  for (const auto& [why, n] : stats.rejected)
    reasons += fmt::format("; {} x {}", n, to_string(why));
  const std::string unusable = fmt::format("{}: only {} of {} scans usable{}", o.input,
                                           stats.accepted, stats.scans, reasons);
  if (stats.accepted < 2) throw io::InputError(unusable);
  info.input = input;
  info.wall_time = wall;
  const Trajectory& online = pipeline.online_trajectory();
  info.log_duration = online.end_time() - online.start_time();
  info.reader_summary = reader.summary();
  if (start_of_session) {
    info.continued = {o.session, start_of_session->unplaced(),
                      start_of_session->placed()->status == LocalizationStatus::found};
  }
  const bool interrupted = signals.received() != 0;
  io::finish_run(out, pipeline, map_builder,
                 interrupted ? io::RunEnd::current : io::RunEnd::complete, &info);
  if (!o.save_session.empty()) io::write_session(o.save_session, pipeline, input);
  warn_about_inputs(imu, online, stats);
  if (!info.map_error.empty()) fmt::print(stderr, "warning: no map: {}\n", info.map_error);
  if (info.map_left_out.count > 0) {
    fmt::print(stderr, "warning: {} keyframes left out of the map: {}\n", info.map_left_out.count,
               info.map_left_out.reason);
  }
  if (!o.quiet && start_of_session) {
    const SE2& at = start_of_session->placed()->pose;
    fmt::print("continued {} ({} kept keyframes): {} at ({:.3f}, {:.3f}, {:.1f} deg){}\n",
               o.session, pipeline.kept_keyframes().size() - stats.kept_keyframes,
               start_of_session->placed()->status == LocalizationStatus::found
                   ? "the first scan found by a whole-map search"
                   : "the first scan registered near --initial-pose",
               at.x(), at.y(), at.theta() / kRadPerDeg,
               start_of_session->unplaced() > 0
                   ? fmt::format(", after {} scans that could not be placed (not used)",
                                 start_of_session->unplaced())
                   : "");
  }
  if (!o.quiet) {
    const RegistrationCounts& r = stats.registrations;
    std::size_t failed = 0;
    for (const auto& [why, n] : r.failed) failed += n;
    fmt::print(
        "{}{} scans ({} used, {} keyframes) in {:.2f} s: {:.0f}x real time, {:.2f} ms per scan\n",
        interrupted ? "interrupted: " : "", stats.scans, stats.accepted, stats.keyframes, wall,
        wall > 0 ? info.log_duration / wall : 0.0,
        1000.0 * wall / static_cast<double>(stats.accepted));
    fmt::print(
        "registrations: {} ({} skip factors, {} failed, {} degenerate, {} poor fit); {} scans on "
        "motion model only\n",
        r.total, r.factors, failed, r.degenerate, r.poor_fit, stats.motion_only);
    if (stats.inferred_sweeps > 0) {
      fmt::print(
          "sweep time: not given for 360-degree scans; {} deskewed over the median scan period, "
          "{:.4f} s "
          "(--sweep-time or preprocess.infer_sweep_time to change)\n",
          stats.inferred_sweeps, stats.inferred_sweep_time);
    }
    std::size_t rejected = 0;
    for (const auto& [why, n] : stats.rejected) rejected += n;
    if (rejected > 0) fmt::print("skipped scans: {}\n", rejected);
    fmt::print(
        "wrote {}/{{trajectory.tum, online.tum, graph.g2o, session.a1s, scans.tsv, stats.json, "
        "map.pgm, map.yaml, map.png, report.html}}\n",
        out.string());
  }
  if (2 * stats.accepted < stats.scans) {
    // The outputs are written, but most of the log was unusable: that is not a success.
    fmt::print(stderr, "a1slam: error: {} (outputs written for those)\n", unusable);
    return 1;
  }
  return interrupted ? StopSignals::exit_code(signals.received()) : 0;
}

}  // namespace

Command add_run_command(CLI::App& parent) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* sub = parent.add_subcommand(
      "run", "Run SLAM on a log; write trajectories, graph, stats, map and report");
  sub->add_option("log", o->input,
                  "Input: CARMEN log (.log, .clf, .log.gz), ROS1 bag (.bag) or ROS 2 bag "
                  "(rosbag2 folder, .mcap, .db3)");
  sub->add_option("-o,--output", o->output, "Output directory");
  sub->add_option("-c,--config", o->config_file,
                  "YAML config overriding the defaults (see --dump-config)");
  sub->add_option("--set", o->assignments, "Override one setting: section.key=value (repeatable)")
      ->allow_extra_args(false);  // one value per --set: a LOG after it stays the LOG
  sub->add_flag("--dump-config", o->dump_config, "Print every setting in effect and exit");
  sub->add_flag("--odometry", o->odometry,
                "Use the log's odometry for prediction and odometry factors");
  sub->add_option(
      "--imu", o->imu_file,
      "Gyro yaw rates (CSV time,yaw_rate, as simulate writes) for prediction and deskewing");
  sub->add_option("--scan-topic", o->topics.scan,
                  "Bags: the LaserScan topic (default: the only one)");
  sub->add_option("--imu-topic", o->topics.imu, "Bags: the Imu topic (default: the only one)");
  sub->add_option("--odom-topic", o->topics.odometry,
                  "Bags: the Odometry topic (default: the only one)");
  sub->add_flag("--bag-imu", o->bag_imu, "Bags: use the bag's gyro for prediction and deskewing");
  sub->add_option("--threads", o->threads, "Registration threads (default: config threads)")
      ->check(CLI::Range(1, 256));
  sub->add_option("--sweep-time", o->sweep_time,
                  "Seconds one sweep takes, when the log does not say (deskewing; 360-degree scans "
                  "without it: the median scan period)")
      ->check(number_at_least(0));
  sub->add_option("--timestamps", o->timestamps,
                  "Scan times: auto (the log's, or scan order when they cannot be times: all "
                  "one value, or mostly not increasing), log, scan-order")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "log", "scan-order"}));
  sub->add_option("--rate", o->rate, "Scans per second, for scan order (Hz)")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  sub->add_option("--initial-pose", o->initial_pose,
                  "First pose as x,y,theta_deg (with --session: in the session's map; default: "
                  "searched for)");
  sub->add_option("--session", o->session,
                  "Continue this saved session (a run's session.a1s) with the log: its first scan "
                  "placed in the session's map, loop closures between old and new keyframes; the "
                  "outputs hold both (trajectory.tum: this log's poses); settings are the "
                  "session's, -c and --set on top");
  sub->add_option("--ground-truth", o->ground_truth,
                  "Reference trajectory (TUM or CARMEN log) to draw and score in the report");
  sub->add_option("--max-scans", o->max_scans, "Stop after this many scans");
  sub->add_option("--checkpoint-every", o->checkpoint_every,
                  "Seconds of data between checkpoints (online.tum, trajectory.tum, graph.g2o, "
                  "session.a1s written atomically as the run goes, at most once per second of "
                  "work; 0: none)")
      ->capture_default_str()
      ->check(number_at_least(0));
  sub->add_flag("--resume", o->resume,
                "Go on from the output directory's last checkpoint (session.a1s): the same input "
                "and options, read on from where the run stopped");
  sub->add_option("--save-session", o->save_session,
                  "Also write the session (the map and all it needs to localize in it or go on) "
                  "here; DIR/session.a1s is written either way");
  sub->add_flag("--no-clobber", o->no_clobber,
                "Refuse an output directory holding an earlier run's outputs (default: replace "
                "them)");
  sub->add_flag("--strict", o->strict,
                "A malformed log line is an error instead of a skipped warning");
  sub->add_flag("-v,--verbose", o->verbose, "Report every skipped scan and warning");
  sub->add_flag("-q,--quiet", o->quiet, "No progress bar or summary");
  return {sub, [o] { return run(*o); }};
}

}  // namespace a1slam::app

#include "a1slam/io/run_outputs.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/report.hpp"
#include "a1slam/io/scan_records.hpp"
#include "a1slam/io/session.hpp"
#include "a1slam/io/tum.hpp"

namespace a1slam::io {

namespace {

nlohmann::json percentiles(std::vector<double> v) {
  if (v.empty()) return nlohmann::json::object();
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  double sum = 0.0;
  for (double x : v) sum += x;
  return {{"p50", at(0.5)},
          {"p90", at(0.9)},
          {"p99", at(0.99)},
          {"max", v.back()},
          {"mean", sum / static_cast<double>(v.size())}};
}

// Counts keyed by an enum, as a JSON object keyed by the enum's name.
template <class Enum>
nlohmann::json by_name(const std::map<Enum, std::size_t>& counts) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, n] : counts) j[to_string(key)] = n;
  return j;
}

// What map.png shows over the grid: the reference (aligned onto the map: it need not share
// the estimate's frame) below the trajectory, a continued session's earlier runs, and the loop
// closures.
std::vector<Curve> map_curves(const Pipeline& pipeline, const RunInfo& info) {
  const Trajectory trajectory = pipeline.trajectory();
  std::vector<Curve> curves;
  if (info.ground_truth) {
    try {
      const SE2 to_map = eval::ape(*info.ground_truth, trajectory, 0.05).alignment.inverse();
      Trajectory reference_in_map;
      for (const auto& p : info.ground_truth->poses())
        reference_in_map.push_back(p.time, to_map * p.pose);
      curves.push_back({reference_in_map, {0.95, 0.55, 0.1}, "ground truth", 3.0});
    } catch (const std::invalid_argument&) {
      // No pose in common: the report says so; the map shows the estimate alone.
    }
  }
  // A continued session's earlier runs (their times start over where one run ends).
  const PoseGraph& graph = pipeline.graph();
  Curve earlier{{}, {0.55, 0.55, 0.6}, "earlier sessions", 1.0, true};
  for (std::size_t i = 1; i < pipeline.session_start(); ++i) {
    if (!(graph.time(i) > graph.time(i - 1))) continue;
    for (const std::size_t pose : {i - 1, i})
      earlier.trajectory.push_back(static_cast<double>(earlier.trajectory.size()),
                                   graph.pose(pose));
  }
  if (!earlier.trajectory.empty()) curves.push_back(std::move(earlier));
  curves.push_back({trajectory, {0.1, 0.35, 0.95}, "a1slam"});
  Curve closures{{}, {0.1, 0.75, 0.2}, "loop closures", 0.6, true};
  for (const Factor& f : graph.factors()) {
    if (f.kind != FactorKind::loop) continue;
    for (const std::size_t pose : {f.from, f.to})  // times only order the segments' ends
      closures.trajectory.push_back(static_cast<double>(closures.trajectory.size()),
                                    graph.pose(pose));
  }
  if (!closures.trajectory.empty()) curves.push_back(std::move(closures));
  return curves;
}

}  // namespace

double peak_memory_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

std::string format_stats_json(const Pipeline& pipeline, const RunInfo& info) {
  const PipelineStats& s = pipeline.stats();
  std::vector<double> pre, reg, solve, total;
  for (const auto& record : s.records) {
    const ScanTimings& t = record.timings;
    pre.push_back(t.preprocess);
    reg.push_back(t.registration);
    solve.push_back(t.solve);
    total.push_back(t.total);
  }
  nlohmann::json j;
  j["input"] = info.input;
  j["ground_truth"] = info.ground_truth_name;
  j["reader"] = info.reader_summary;
  const RegistrationCounts& r = s.registrations;
  j["scans"] = {{"read", s.scans},
                {"used", s.accepted},
                {"keyframes", s.keyframes},
                {"rejected", by_name(s.rejected)}};
  j["registrations"] = {{"total", r.total},           {"gicp_iterations", r.iterations},
                        {"skip_factors", r.factors},  {"failed", by_name(r.failed)},
                        {"degenerate", r.degenerate}, {"poor_fit", r.poor_fit}};
  j["front_end"] = {{"anchors", by_name(s.anchors)}, {"correlative", by_name(s.correlative)}};
  j["motion"] = {{"redeskews", s.redeskews},
                 {"motion_only_scans", s.motion_only},
                 {"standing_still_scans", s.standing_still},
                 {"turn_hypotheses", s.turn_hypotheses},
                 {"held_along_free_direction", s.held},
                 {"imu_ignored", s.imu_ignored},
                 {"odometry_jumps", s.odometry_jumps}};
  j["sweep"] = {{"inferred_scans", s.inferred_sweeps}, {"inferred_time_s", s.inferred_sweep_time}};
  const LoopStats& loops = pipeline.loop_stats();
  j["loops"] = {
      {"kept_keyframes", s.kept_keyframes},     {"searches", loops.searches},
      {"candidates", loops.candidates},         {"accepted", loops.accepted},
      {"place_searches", loops.place_searches}, {"place_accepted", loops.place_accepted},
      {"rejected", by_name(loops.rejected)},    {"outliers_in_graph", s.last_global.outliers},
      {"global_solves", s.global_solves},       {"global_solve_seconds", s.global_seconds},
      {"global_lag_scans", s.global_lag_scans}};
  j["graph"] = {{"poses", pipeline.graph().size()}, {"factors", pipeline.graph().factors().size()}};
  if (!info.continued.session.empty()) {
    j["continued"] = {{"session", info.continued.session},
                      {"first_pose", pipeline.session_start()},
                      {"unplaced_scans", info.continued.unplaced_scans},
                      {"searched", info.continued.searched}};
  }
  j["window_solve"] = {{"iterations", s.window_iterations}};
  j["batch_solve"] = {{"iterations", info.batch.iterations},
                      {"converged", info.batch.converged},
                      {"initial_cost", info.batch.initial_cost},
                      {"final_cost", info.batch.final_cost},
                      {"seconds", info.batch_seconds}};
  j["timing_us"] = {{"preprocess", percentiles(pre)},
                    {"registration", percentiles(reg)},
                    {"solve", percentiles(solve)},
                    {"total", percentiles(total)}};
  j["log_duration_s"] = info.log_duration;
  j["wall_time_s"] = info.wall_time;
  j["real_time_factor"] = info.wall_time > 0.0 ? info.log_duration / info.wall_time : 0.0;
  j["threads"] = pipeline.config().threads;
  j["peak_memory_mib"] = peak_memory_mib();
  j["interrupted"] = info.interrupted;
  j["map"] = {{"left_out_keyframes", info.map_left_out.count},
              {"left_out_reason", info.map_left_out.reason},
              {"error", info.map_error}};
  j["config"] = dump_config(pipeline.config());
  return j.dump(2) + "\n";
}

void write_localization_outputs(const std::filesystem::path& dir, const Localizer& localizer,
                                const std::vector<LocalizationResult>& results,
                                const LocalizationInfo& info, const SlamConfig& config) {
  write_tum(dir / "trajectory.tum", localizer.trajectory());
  std::string table =
      "time\tstatus\tx\ty\ttheta_deg\tfitness_m\tinlier_ratio\tsearched\tsearch_score\t"
      "search_rival_score\tmicroseconds\n";
  std::vector<double> micros;
  for (const LocalizationResult& r : results) {
    const bool placed =
        r.status != LocalizationStatus::lost && r.status != LocalizationStatus::skipped;
    fmt::format_to(
        std::back_inserter(table),
        "{:.6f}\t{}\t{:.4f}\t{:.4f}\t{:.3f}\t{:.5f}\t{:.3f}\t{:d}\t{:.3f}\t{:.3f}\t{:.0f}\n",
        r.time, to_string(r.status), placed ? r.pose.x() : 0.0, placed ? r.pose.y() : 0.0,
        placed ? r.pose.theta() * 180.0 / M_PI : 0.0, r.registration.fitness,
        r.registration.inlier_ratio, r.searched, r.search.score, r.search.distinct_score,
        1e6 * r.seconds);
    micros.push_back(1e6 * r.seconds);
  }
  write_file_atomic(dir / "localization.tsv", table);
  const LocalizationStats& s = localizer.stats();
  nlohmann::json j;
  j["input"] = info.input;
  j["map"] = info.map;
  j["map_keyframes"] = localizer.map().size();
  j["scans"] = {
      {"total", s.scans},         {"tracked", s.tracked}, {"found_by_search", s.found},
      {"predicted", s.predicted}, {"lost", s.lost},       {"skipped_out_of_order", s.skipped}};
  j["searches"] = s.searches;
  j["relocalizations"] = s.relocalized;
  j["timing_us"] = percentiles(micros);
  j["log_duration_s"] = info.log_duration;
  j["wall_time_s"] = info.wall_time;
  j["real_time_factor"] = info.wall_time > 0.0 ? info.log_duration / info.wall_time : 0.0;
  j["peak_memory_mib"] = peak_memory_mib();
  j["interrupted"] = info.interrupted;
  j["config"] = dump_config(config);
  write_file_atomic(dir / "stats.json", j.dump(2) + "\n");
}

void write_map_outputs(const std::filesystem::path& dir, const OccupancyGrid& grid,
                       const std::vector<Curve>& curves) {
  write_map_server(dir / "map", grid);
  write_map_png(dir / "map.png", grid, curves);
}

const std::vector<std::string>& run_output_names() {
  static const std::vector<std::string>
      names{
          "trajectory.tum", "online.tum", "graph.g2o",        "stats.json",
          "scans.tsv",      "map.pgm",    "map.yaml",         "map.png",
          "report.html",    kSessionFile, "ape_over_time.png"};  // the last: written by earlier
                                                                 // versions, removed with the rest
  return names;
}

void prepare_output_dir(const std::filesystem::path& dir, bool refuse_existing) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error || !std::filesystem::is_directory(dir))
    throw InputError(dir.string() + ": cannot make the output directory: " + error.message());
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw InputError(dir.string() + ": output directory is not writable");
  std::vector<std::string> existing;
  for (const auto& name : run_output_names()) {
    if (std::filesystem::exists(dir / name)) existing.push_back(name);
  }
  // Half-written files of a killed run (write_file_atomic's temporaries) are never outputs.
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string file = entry.path().filename().string();
    for (const auto& name : run_output_names()) {
      if (file.rfind(name + ".tmp.", 0) == 0) std::filesystem::remove(entry.path());
    }
  }
  if (existing.empty()) return;
  if (refuse_existing) {
    throw InputError(
        fmt::format("{}: holds an earlier run's outputs ({}); choose another "
                    "directory, or leave out --no-clobber to replace them",
                    dir.string(), fmt::join(existing, ", ")));
  }
  for (const auto& name : existing) std::filesystem::remove(dir / name);
}

void write_checkpoint(const std::filesystem::path& dir, const Pipeline& pipeline,
                      const std::string& input) {
  write_tum(dir / "online.tum", pipeline.online_trajectory());
  write_tum(dir / "trajectory.tum", pipeline.trajectory());
  write_g2o(dir / "graph.g2o", pipeline.graph());
  write_session(dir / kSessionFile, pipeline, input);
}

void finish_run(const std::filesystem::path& dir, Pipeline& pipeline, MapBuilder& map_builder,
                RunEnd end, RunInfo* info) {
  info->interrupted = end == RunEnd::current;
  if (end == RunEnd::complete) {
    const auto start = std::chrono::steady_clock::now();
    info->batch = pipeline.optimize_all();
    info->batch_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  map_builder.submit(pipeline.map_keyframes());  // the final poses: a rebuild where they moved
  if (end == RunEnd::complete)
    map_builder.wait_idle();
  else
    map_builder.wait_idle_for(kCurrentMapWait);
  const auto grid = map_builder.latest();
  info->map_left_out = map_builder.left_out();
  if (!grid || grid->empty())
    info->map_error = info->map_left_out.count > 0 ? info->map_left_out.reason : "no scan to map";
  write_run_outputs(dir, pipeline, *info, grid && !grid->empty() ? grid.get() : nullptr);
}

void write_run_outputs(const std::filesystem::path& dir, const Pipeline& pipeline,
                       const RunInfo& info, const OccupancyGrid* grid) {
  write_checkpoint(dir, pipeline, info.input);
  write_scan_records(dir / "scans.tsv", pipeline.stats().records);
  if (grid != nullptr) write_map_outputs(dir, *grid, map_curves(pipeline, info));
  // After the map is drawn, so that the peak memory includes it.
  write_file_atomic(dir / "stats.json", format_stats_json(pipeline, info));
  write_run_report(dir, ReportOptions{info.ground_truth, info.ground_truth_name});
}

}  // namespace a1slam::io

// io/run_outputs.hpp — what `a1slam run` leaves in its output directory: trajectories (TUM),
// the graph (g2o) and statistics (JSON), each written atomically.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "a1slam/io/map_files.hpp"
#include "a1slam/localizer.hpp"
#include "a1slam/pipeline.hpp"

namespace a1slam::io {

/// A saved session a run went on from (`run --session`).
struct ContinuedSession {
  std::string session;             ///< the file read ("" when the run started afresh)
  std::size_t unplaced_scans = 0;  ///< scans before the first placed in its map (not used)
  bool searched = false;           ///< placed by a whole-map search (not --initial-pose)
};

struct RunInfo {
  std::optional<Trajectory> ground_truth;  ///< drawn on the map and scored when given
  std::string ground_truth_name;           ///< where it was read from (stats.json keeps it)
  std::string input;                       ///< the log that was run
  double log_duration = 0.0;               ///< s between the first and the last used scan
  double wall_time = 0.0;                  ///< s spent in the pipeline
  SolveReport batch;                       ///< the final whole-graph solve
  double batch_seconds = 0.0;
  std::string reader_summary;
  bool interrupted = false;  ///< stopped by a signal before the end of its input
  LeftOut map_left_out;      ///< keyframes the map could not take
  std::string map_error;     ///< why there is no map, when there is none
  ContinuedSession continued;
};

/// How a run ends. `complete` solves the whole graph and waits for the map to catch up;
/// `current` (after a stop signal) keeps the estimates as they are and waits at most
/// `kCurrentMapWait` for the map, so saving takes a bounded time.
enum class RunEnd { complete, current };
inline constexpr double kCurrentMapWait = 5.0;  ///< s

/// The end of every run, the CLI's and the node's: the final solve (for `complete`), the map
/// from the builder, and every output written into `dir`. Fills `info`'s batch, map and
/// interruption fields.
void finish_run(const std::filesystem::path& dir, Pipeline& pipeline, MapBuilder& map_builder,
                RunEnd end, RunInfo* info);

/// The files a run writes into its directory.
const std::vector<std::string>& run_output_names();
/// Makes `dir` (creating it) ready for a new run's outputs: a clear error when it cannot be
/// written, and the outputs of an earlier run there removed — or, with `refuse_existing`, an
/// error naming them — so old and new files never mix.
void prepare_output_dir(const std::filesystem::path& dir, bool refuse_existing);

/// What a run writes as it goes, so that a kill loses at most one interval: the online and the
/// current trajectories, the graph and the session (`a1slam run --resume` goes on from it),
/// each atomically. `input`: what the run reads.
void write_checkpoint(const std::filesystem::path& dir, const Pipeline& pipeline,
                      const std::string& input);
/// The session file in a run's directory.
inline constexpr const char* kSessionFile = "session.a1s";

/// Percentiles (p50, p90, p99, max, mean) of each stage's time, in µs.
std::string format_stats_json(const Pipeline& pipeline, const RunInfo& info);
/// Peak resident memory of this process so far (MiB).
double peak_memory_mib();

/// Writes trajectory.tum (current estimates), online.tum, graph.g2o, session.a1s, scans.tsv,
/// stats.json, from `grid` (when there is one) map.pgm + map.yaml and map.png (trajectory,
/// loop closures and ground truth if given), and last report.html from those files.
void write_run_outputs(const std::filesystem::path& dir, const Pipeline& pipeline,
                       const RunInfo& info, const OccupancyGrid* grid);

/// What `a1slam localize` writes into `dir`: trajectory.tum (every scan not lost, in the
/// map's frame), localization.tsv (each scan's status, pose, registration and whole-map
/// search) and stats.json.
struct LocalizationInfo {
  std::string input, map;     ///< the log, and the session or map_server map localized in
  double log_duration = 0.0;  ///< s
  double wall_time = 0.0;     ///< s
  bool interrupted = false;
};
void write_localization_outputs(const std::filesystem::path& dir, const Localizer& localizer,
                                const std::vector<LocalizationResult>& results,
                                const LocalizationInfo& info, const SlamConfig& config);

/// map.pgm, map.yaml and map.png in dir; the curves are drawn on map.png.
void write_map_outputs(const std::filesystem::path& dir, const OccupancyGrid& grid,
                       const std::vector<Curve>& curves);

}  // namespace a1slam::io

// io/run_outputs.hpp — what `a1slam run` leaves in its output directory: trajectories (TUM),
// the graph (g2o) and statistics (JSON), each written atomically.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "a1slam/io/map_files.hpp"
#include "a1slam/pipeline.hpp"

namespace a1slam::io {

struct RunInfo {
  std::optional<Trajectory> ground_truth;  ///< drawn on the map and scored when given
  std::string input;                       ///< the log that was run
  double log_duration = 0.0;               ///< s between the first and the last used scan
  double wall_time = 0.0;                  ///< s spent in the pipeline
  SolveReport batch;                       ///< the final whole-graph solve
  double batch_seconds = 0.0;
  std::string reader_summary;
};

/// Percentiles (p50, p90, p99, max, mean) of each stage's time, in µs.
std::string format_stats_json(const Pipeline& pipeline, const RunInfo& info);
/// Peak resident memory of this process so far (MiB).
double peak_memory_mib();

/// Writes trajectory.tum (current estimates), online.tum, graph.g2o, stats.json, and from
/// `grid` map.pgm + map.yaml, map.png (trajectory, and ground truth if given) and report.html.
void write_run_outputs(const std::filesystem::path& dir, const Pipeline& pipeline,
                       const RunInfo& info, const OccupancyGrid& grid);

/// map.pgm, map.yaml and map.png in dir; the curves are drawn on map.png.
void write_map_outputs(const std::filesystem::path& dir, const OccupancyGrid& grid,
                       const std::vector<Curve>& curves);

}  // namespace a1slam::io

// io/run_outputs.hpp — what `a1slam run` leaves in its output directory: trajectories (TUM),
// the graph (g2o) and statistics (JSON), each written atomically.
#pragma once

#include <filesystem>
#include <string>

#include "a1slam/pipeline.hpp"

namespace a1slam::io {

struct RunInfo {
  std::string input;           ///< the log that was run
  double log_duration = 0.0;   ///< s between the first and the last used scan
  double wall_time = 0.0;      ///< s spent in the pipeline
  SolveReport batch;           ///< the final whole-graph solve
  double batch_seconds = 0.0;
  std::string reader_summary;
};

/// Percentiles (p50, p90, p99, max, mean) of each stage's time, in µs.
std::string format_stats_json(const Pipeline& pipeline, const RunInfo& info);
/// Peak resident memory of this process so far (MiB).
double peak_memory_mib();

/// Writes trajectory.tum (current estimates), online.tum, graph.g2o and stats.json into dir.
void write_run_outputs(const std::filesystem::path& dir, const Pipeline& pipeline, const RunInfo& info);

}  // namespace a1slam::io

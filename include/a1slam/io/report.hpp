// io/report.hpp — report.html, the page a user reads after a run: a summary table, plots over
// the run with its bad stretches marked, and a map to zoom, pan and hover. One self-contained
// file (no network, no external scripts or fonts), built from the run's output files alone, so
// that `a1slam report DIR` rebuilds what `a1slam run` wrote.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "a1slam/trajectory.hpp"

namespace a1slam::io {

struct ReportOptions {
  std::optional<Trajectory> ground_truth;  ///< scored (APE, RPE, tracking) and drawn when given
  std::string ground_truth_name;           ///< how the report names it
};

/// The report of the run whose outputs are in `dir`: reads stats.json (required), scans.tsv,
/// trajectory.tum, graph.g2o and map.yaml (each when there), and returns the page. Throws
/// InputError naming a file that is missing or does not parse.
std::string format_run_report(const std::filesystem::path& dir, const ReportOptions& options);

/// Writes format_run_report's page to `dir`/report.html atomically.
void write_run_report(const std::filesystem::path& dir, const ReportOptions& options);

}  // namespace a1slam::io

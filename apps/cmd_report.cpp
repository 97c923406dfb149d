// a1slam report DIR: rebuilds report.html from the outputs a run left in DIR, scoring it against
// a reference trajectory when one is given (or was given to the run and is still there).
#include <fmt/core.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/report.hpp"
#include "a1slam/io/sim_files.hpp"
#include "commands.hpp"

namespace a1slam::app {

namespace {

struct ReportCommandOptions {
  std::string dir, ground_truth;
  double rate = 10.0;
};

// The reference the run was scored against, as its stats.json names it, when that file is
// still there.
std::string run_ground_truth(const std::filesystem::path& dir) {
  const std::filesystem::path stats = dir / "stats.json";
  if (!std::filesystem::exists(stats)) return "";
  const auto j = nlohmann::json::parse(io::read_file(stats), nullptr, false);
  if (!j.is_object() || !j.contains("ground_truth") || !j["ground_truth"].is_string()) return "";
  const std::string path = j["ground_truth"].get<std::string>();
  return !path.empty() && std::filesystem::exists(path) ? path : "";
}

int run_report(const ReportCommandOptions& o) {
  io::ReportOptions options;
  options.ground_truth_name = o.ground_truth.empty() ? run_ground_truth(o.dir) : o.ground_truth;
  if (!options.ground_truth_name.empty())
    options.ground_truth = io::read_trajectory(options.ground_truth_name, o.rate);
  io::write_run_report(o.dir, options);
  fmt::print("wrote {}/report.html{}\n", o.dir,
             options.ground_truth ? " (scored against " + options.ground_truth_name + ")" : "");
  return 0;
}

}  // namespace

Command add_report_command(CLI::App& parent) {
  auto o = std::make_shared<ReportCommandOptions>();
  CLI::App* sub = parent.add_subcommand(
      "report",
      "Rebuild report.html from a run's outputs (stats.json, scans.tsv, trajectory, "
      "graph, map)");
  sub->add_option("dir", o->dir, "The run's output directory")->required();
  sub->add_option("--ground-truth", o->ground_truth,
                  "Reference trajectory (TUM or CARMEN log) to score and draw; default: the "
                  "run's own --ground-truth, when that file is still there");
  sub->add_option("--rate", o->rate,
                  "Scan rate (Hz) for a CARMEN reference read in scan order (see run --rate)")
      ->check(number_at_least(0.0, true));
  return {sub, [o] { return run_report(*o); }};
}

}  // namespace a1slam::app

#include "a1slam/io/run_outputs.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/tum.hpp"

namespace a1slam::io {

namespace {

nlohmann::json percentiles(std::vector<double> v) {
  if (v.empty()) return nlohmann::json::object();
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))]; };
  double sum = 0.0;
  for (double x : v) sum += x;
  return {{"p50", at(0.5)}, {"p90", at(0.9)}, {"p99", at(0.99)}, {"max", v.back()}, {"mean", sum / static_cast<double>(v.size())}};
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
  for (const auto& t : s.timings) {
    pre.push_back(t.preprocess);
    reg.push_back(t.registration);
    solve.push_back(t.solve);
    total.push_back(t.total);
  }
  nlohmann::json j;
  j["input"] = info.input;
  j["reader"] = info.reader_summary;
  j["scans"] = {{"read", s.scans}, {"used", s.accepted}, {"keyframes", s.keyframes}, {"rejected", s.rejected}};
  j["registrations"] = {{"total", s.registrations}, {"skip_factors", s.skip_factors}, {"failed", s.failed},
                        {"degenerate", s.degenerate}, {"poor_fit", s.poor_fit}};
  j["motion"] = {{"recoveries", s.recoveries}, {"redeskews", s.redeskews}, {"motion_only_scans", s.motion_only}};
  j["graph"] = {{"poses", pipeline.graph().size()}, {"factors", pipeline.graph().factors().size()}};
  j["batch_solve"] = {{"iterations", info.batch.iterations}, {"converged", info.batch.converged},
                      {"initial_cost", info.batch.initial_cost}, {"final_cost", info.batch.final_cost},
                      {"seconds", info.batch_seconds}};
  j["timing_us"] = {{"preprocess", percentiles(pre)}, {"registration", percentiles(reg)},
                    {"solve", percentiles(solve)}, {"total", percentiles(total)}};
  j["log_duration_s"] = info.log_duration;
  j["wall_time_s"] = info.wall_time;
  j["real_time_factor"] = info.wall_time > 0.0 ? info.log_duration / info.wall_time : 0.0;
  j["threads"] = pipeline.config().threads;
  j["peak_memory_mib"] = peak_memory_mib();
  j["config"] = dump_config(pipeline.config());
  return j.dump(2) + "\n";
}

void write_run_outputs(const std::filesystem::path& dir, const Pipeline& pipeline, const RunInfo& info) {
  write_tum(dir / "trajectory.tum", pipeline.trajectory());
  write_tum(dir / "online.tum", pipeline.online_trajectory());
  write_g2o(dir / "graph.g2o", pipeline.graph());
  write_file_atomic(dir / "stats.json", format_stats_json(pipeline, info));
}

}  // namespace a1slam::io

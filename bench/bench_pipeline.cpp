// bench_pipeline — the whole SLAM pipeline on a long simulated run: per-scan cost by stage in
// blocks of 1000 scans (it must stay flat as the trajectory grows), real-time factor, the
// final batch solve and peak memory. Prints JSON.
//   bench_pipeline [--preset office_loop] [--seed S] [--scans 10000] [--beams 720] [--rate 10]
//                  [--window 12] [--threads 2] [--still 0]
//                  [--set section.key=value]...   (any setting, as `a1slam run --set`)
// --preset: the simulated run's world, path and gait (`a1slam simulate --preset`), walked for
// --scans scans; the A1 presets' world is the 5 m motion-capture room.
// --still N: then N more scans standing still (the last scan seen again), with the memory and
// the graph's growth over them.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/run_outputs.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/sim/simulator.hpp"

namespace {

// Resident memory now (MiB), from /proc/self/statm: what the pipeline holds as it goes.
double resident_mib() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  long pages = 0, resident = 0;
  if (f != nullptr) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1048576.0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace a1slam;
  std::size_t scans = 10000, still = 0;
  int beams = 720, window = 12, threads = 2;
  double rate = 10.0;
  std::vector<std::string> assignments;
  std::string preset_name = "office_loop";
  std::optional<std::uint64_t> seed;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const double value = std::atof(argv[i + 1]);
    if (flag == "--set")
      assignments.emplace_back(argv[i + 1]);
    else if (flag == "--preset")
      preset_name = argv[i + 1];
    else if (flag == "--seed")
      seed = static_cast<std::uint64_t>(value);
    else if (flag == "--scans")
      scans = static_cast<std::size_t>(value);
    else if (flag == "--still")
      still = static_cast<std::size_t>(value);
    else if (flag == "--beams")
      beams = static_cast<int>(value);
    else if (flag == "--rate")
      rate = value;
    else if (flag == "--window")
      window = static_cast<int>(value);
    else if (flag == "--threads")
      threads = static_cast<int>(value);
    else {
      std::cerr << "bench_pipeline: unknown option " << flag << "\n";
      return 2;
    }
  }
  // By default laps of the office's corridor ring at walking speed, with the legged gait.
  sim::SimulationSettings s;
  try {
    s = sim::preset(preset_name);
  } catch (const std::exception& e) {
    std::cerr << "bench_pipeline: " << e.what() << "\n";
    return 2;
  }
  if (seed) s.seed = *seed;
  s.lidar.beams = beams;
  s.lidar.rate = rate;
  s.path.duration = static_cast<double>(scans) / rate;
  const auto sim_start = std::chrono::steady_clock::now();
  const sim::SimulatedRun run = sim::simulate(s);
  const double sim_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sim_start).count();

  SlamConfig config;
  config.window.size = window;
  config.threads = threads;
  try {
    for (const auto& a : assignments) io::set_config_value(a, &config);
  } catch (const std::exception& e) {
    std::cerr << "bench_pipeline: " << e.what() << "\n";
    return 2;
  }
  Pipeline pipeline(config);
  std::vector<ScanResult> results;
  results.reserve(run.scans.size());
  std::vector<double> block_rss;  // MiB resident at the start of each block of 1000 scans
  const double before_run = resident_mib();  // the simulated run itself, held by the benchmark
  const auto start = std::chrono::steady_clock::now();
  for (const Scan& scan : run.scans) {
    if (results.size() % 1000 == 0) block_rss.push_back(resident_mib());
    ScanResult r = pipeline.add_scan(scan);
    r.scan.reset();  // keep the results small
    results.push_back(std::move(r));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json standing;
  if (still > 0) {
    const double rss_before = resident_mib();
    const std::size_t factors_before = pipeline.graph().factors().size();
    Scan again = run.scans.back();
    for (std::size_t i = 0; i < still; ++i) {
      again.timestamp += 1.0 / rate;
      pipeline.add_scan(again);
    }
    standing = {{"scans", still},
                {"resident_growth_mib", resident_mib() - rss_before},
                {"factors_added", pipeline.graph().factors().size() - factors_before},
                {"standing_still_scans", pipeline.stats().standing_still}};
  }
  const auto batch_start = std::chrono::steady_clock::now();
  const SolveReport batch = pipeline.optimize_all();
  const double batch_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - batch_start).count();

  nlohmann::json blocks = nlohmann::json::array();
  for (std::size_t b = 0; b < results.size(); b += 1000) {
    std::vector<double> pre, reg, solve, total;
    std::size_t corrections = 0;
    for (std::size_t i = b; i < std::min(results.size(), b + 1000); ++i) {
      corrections += results[i].corrected ? 1 : 0;
      pre.push_back(results[i].timings.preprocess);
      reg.push_back(results[i].timings.registration);
      solve.push_back(results[i].timings.solve);
      total.push_back(results[i].timings.total);
    }
    double sum = 0.0;
    for (const double t : total) sum += t;
    blocks.push_back({{"first_scan", b},
                      {"resident_mib", block_rss[b / 1000]},
                      {"mean_total_us", sum / static_cast<double>(total.size())},
                      {"global_corrections", corrections},
                      {"median_us",
                       {{"preprocess", median(pre)},
                        {"registration", median(reg)},
                        {"solve", median(solve)},
                        {"total", median(total)}}}});
  }
  const double duration = run.scans.size() / rate;
  nlohmann::json out = {
      {"benchmark", "pipeline"},
      {"workload",
       {{"scans", run.scans.size()},
        {"beams", beams},
        {"rate_hz", rate},
        {"window", window},
        {"threads", threads},
        {"settings", assignments},
        {"preset", preset_name},
        {"world", s.world.name},
        {"path_m", run.ground_truth.path_length()}}},
      {"simulation_seconds", sim_seconds},
      {"wall_seconds", wall},
      {"ms_per_scan", 1000.0 * wall / static_cast<double>(run.scans.size())},
      {"real_time_factor", duration / wall},
      {"blocks_of_1000", blocks},
      {"standing_still", standing},
      {"batch_solve",
       {{"seconds", batch_seconds},
        {"iterations", batch.iterations},
        {"poses", pipeline.graph().size()},
        {"factors", pipeline.graph().factors().size()}}},
      {"ape_online_m", eval::ape(run.ground_truth, pipeline.online_trajectory()).translation.rmse},
      {"ape_final_m", eval::ape(run.ground_truth, pipeline.trajectory()).translation.rmse},
      {"loop_closure",
       {{"kept_keyframes", pipeline.stats().kept_keyframes},
        {"accepted", pipeline.loop_stats().accepted},
        {"global_solves", pipeline.stats().global_solves},
        {"global_solve_seconds", pipeline.stats().global_seconds},
        {"global_lag_scans", pipeline.stats().global_lag_scans}}},
      {"peak_memory_mib", io::peak_memory_mib()},
      {"resident_before_run_mib", before_run},
      {"pipeline_peak_mib", io::peak_memory_mib() - before_run},
      {"redeskews", pipeline.stats().redeskews},
      {"window_iterations_per_scan",
       static_cast<double>(pipeline.stats().window_iterations) /
           std::max<double>(1.0, static_cast<double>(pipeline.stats().accepted))},
      {"gicp_iterations_per_registration",
       static_cast<double>(pipeline.stats().registrations.iterations) /
           std::max<double>(1.0, static_cast<double>(pipeline.stats().registrations.total))}};
  std::cout << out.dump(2) << "\n";
  return 0;
}

// bench_localization — localization in a saved map against mapping: the map is a simulated
// office run of 300 s (about 1000 kept keyframes), a second run (another seed) is localized
// in it. localize_scan: per-scan cost with a known start (tracking); map_scan: the pipeline's
// per-scan cost on the same scans, for comparison; global_search: an unknown start searched
// for in the whole map, an ambiguous search's poses followed over the next scans
// (localization.hypothesis_scans in all) until one is found. Counters: keyframes in the map,
// found_share, searches weak or ambiguous, err_mm of the found pose.
// Run with --benchmark_format=json.
#include <benchmark/benchmark.h>

#include "a1slam/config.hpp"
#include "a1slam/eval/metrics.hpp"
#include "a1slam/localizer.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/sim/simulator.hpp"

namespace {

using namespace a1slam;

struct World {
  LocalizationMap map;
  SE2 T_world_map;
  sim::SimulatedRun second;
};

const World& world() {
  static const World w = [] {
    sim::SimulationSettings settings = sim::preset("office_loop");
    settings.path.duration = 300.0;
    const sim::SimulatedRun first = sim::simulate(settings);
    SlamConfig config;
    config.global.background = false;
    Pipeline pipeline(config);
    for (const Scan& scan : first.scans) pipeline.add_scan(scan);
    pipeline.optimize_all();
    World out;
    out.map = LocalizationMap::from_keyframes(pipeline.map_keyframes());
    out.T_world_map = eval::ape(first.ground_truth, pipeline.trajectory(), 1e-6).alignment;
    settings.seed = 7;
    settings.path.duration = 60.0;
    out.second = sim::simulate(settings);
    return out;
  }();
  return w;
}

void BM_localize_scan(benchmark::State& state) {
  const World& w = world();
  const SE2 start = w.T_world_map.inverse() * w.second.ground_truth[0].pose;
  auto localizer = std::make_unique<Localizer>(w.map, SlamConfig{}, start);
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == w.second.scans.size()) {
      state.PauseTiming();
      localizer = std::make_unique<Localizer>(w.map, SlamConfig{}, start);
      i = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(localizer->add_scan(w.second.scans[i++]));
  }
  state.counters["keyframes"] = static_cast<double>(w.map.size());
  state.counters["tracked_share"] = static_cast<double>(localizer->stats().tracked) /
                                    static_cast<double>(localizer->stats().scans);
}
BENCHMARK(BM_localize_scan)->Name("localize_scan")->Unit(benchmark::kMillisecond);

void BM_map_scan(benchmark::State& state) {
  const World& w = world();
  SlamConfig config;
  config.global.background = false;
  auto pipeline = std::make_unique<Pipeline>(config);
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == w.second.scans.size()) {
      state.PauseTiming();
      pipeline = std::make_unique<Pipeline>(config);
      i = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(pipeline->add_scan(w.second.scans[i++]));
  }
}
BENCHMARK(BM_map_scan)->Name("map_scan")->Unit(benchmark::kMillisecond);

void BM_global_search(benchmark::State& state) {
  const World& w = world();
  const SlamConfig config;
  const auto scans = static_cast<std::size_t>(config.localization.hypothesis_scans);
  std::size_t i = 0, found = 0, n = 0, weak = 0, ambiguous = 0;
  double error = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    Localizer localizer(w.map, config);
    i = (i + 97) % (w.second.scans.size() - scans);
    state.ResumeTiming();
    // The search and, when it is ambiguous, the scans over which its poses are followed.
    LocalizationResult r;
    for (std::size_t k = 0; k < scans && r.status != LocalizationStatus::found; ++k) {
      r = localizer.add_scan(w.second.scans[i + k]);
      if (k == 0) {
        state.PauseTiming();
        if (!r.search.found) ++weak;
        if (r.search.found && r.search.distinct_score > 0.9 * r.search.score) ++ambiguous;
        state.ResumeTiming();
      }
    }
    state.PauseTiming();
    ++n;
    if (r.status == LocalizationStatus::found) {
      ++found;
      const double t = r.time;
      error += ((w.T_world_map * r.pose).translation() -
                w.second.ground_truth.interpolate(t)->translation())
                   .norm();
    }
    state.ResumeTiming();
  }
  state.counters["keyframes"] = static_cast<double>(w.map.size());
  state.counters["found_share"] = static_cast<double>(found) / static_cast<double>(n);
  state.counters["weak"] = static_cast<double>(weak);
  state.counters["ambiguous"] = static_cast<double>(ambiguous);
  state.counters["err_mm"] = found > 0 ? 1000.0 * error / static_cast<double>(found) : 0.0;
}
BENCHMARK(BM_global_search)->Name("global_search")->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace

BENCHMARK_MAIN();

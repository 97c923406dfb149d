// bench_correlative — the correlative matcher: one search over the default window (±2 m, ±90°,
// 5 cm) for 180- and 720-beam scans, and building a keyframe's grid stack. The source is 1.2 m
// and 40° from where the prior puts it, in the office world (middle room) with 1 cm range noise;
// counters err_mm and err_deg hold the match's error against the true motion, `evaluated` the
// candidates scored; and building a loop closure's submap of 11 keyframes. Single-threaded. Run
// with --benchmark_format=json.
#include <benchmark/benchmark.h>

#include <numbers>

#include "a1slam/correlative_matcher.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sim/world.hpp"
#include "scan_factory.hpp"

namespace {

using namespace a1slam;

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<Eigen::Vector2d> points(const SE2& pose, int beams, unsigned seed) {
  return preprocess(test::static_scan(sim::office(), pose, beams, 0.01, 30.0, seed),
                    PreprocessSettings{})
      .points;
}

void BM_match(benchmark::State& state) {
  const int beams = static_cast<int>(state.range(0));
  const SE2 a(-0.5, -1.5, 0.1), b = a * SE2(1.0, -0.1, 40 * kDeg);  // in the middle room
  const CorrelativeTarget target(points(a, beams, 1), CorrelativeSettings{});
  const std::vector<Eigen::Vector2d> source = points(b, beams, 2);
  const SE2 truth = a.between(b);
  const SE2 prior(truth.x() - 1.2, truth.y(), truth.theta() - 40 * kDeg);
  CorrelativeMatch m;
  for (auto _ : state) {
    m = match(target, source, prior);
    benchmark::DoNotOptimize(m);
  }
  const SE2 error = truth.between(m.T_target_source);
  state.counters["err_mm"] = 1000.0 * error.translation().norm();
  state.counters["err_deg"] = std::abs(error.theta()) / kDeg;
  state.counters["evaluated"] = static_cast<double>(m.evaluated);
  state.counters["angles"] = static_cast<double>(m.angles);
  state.counters["points"] = static_cast<double>(source.size());
}
BENCHMARK(BM_match)->Name("correlative_match")->Arg(180)->Arg(720)->Unit(benchmark::kMillisecond);

void BM_target(benchmark::State& state) {
  const int beams = static_cast<int>(state.range(0));
  const std::vector<Eigen::Vector2d> keyframe = points(SE2(-0.5, -1.5, 0.1), beams, 1);
  for (auto _ : state) {
    const CorrelativeTarget target(keyframe, CorrelativeSettings{});
    benchmark::DoNotOptimize(target.width());
  }
  const CorrelativeTarget target(keyframe, CorrelativeSettings{});
  state.counters["cells_per_level"] = static_cast<double>(target.width() * target.height());
}
BENCHMARK(BM_target)->Name("correlative_target")->Arg(180)->Arg(720)->Unit(benchmark::kMillisecond);

// A loop closure's submap: the given number of 720-beam keyframes 0.3 m and 3° apart, merged.
void BM_submap_target(benchmark::State& state) {
  std::vector<Eigen::Vector2d> merged;
  for (int k = 0; k < state.range(0); ++k) {
    const SE2 pose(-0.5 + 0.3 * k, -1.5, 0.1 + 3 * k * kDeg);
    for (const auto& p : points(pose, 720, static_cast<unsigned>(k))) merged.push_back(pose * p);
  }
  for (auto _ : state) {
    const CorrelativeTarget target(merged, CorrelativeSettings{});
    benchmark::DoNotOptimize(target.width());
  }
  state.counters["points"] = static_cast<double>(merged.size());
}
BENCHMARK(BM_submap_target)
    ->Name("correlative_submap_target")
    ->Arg(11)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// bench_solver — our Gauss-Newton solvers against Ceres (sparse normal Cholesky on
// SuiteSparse, Levenberg-Marquardt) on the pipeline's two problems: the per-scan fixed-lag
// window (13 free poses) and the whole-graph batch solve (N poses).
//
// The graph is synthetic and known: poses along a loop at walking speed, each with skip
// factors to the 12 poses before it (measurements = truth + noise at the fixed sigmas),
// initial estimates chained from noisy measurements, so it drifts like dead reckoning.
// Counters: cost (½ Σ eᵀΩe after the solve, the same function for both), err_mm (mean
// position error against the truth), iterations. Run with --benchmark_format=json.
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <random>

#include "a1slam/pose_graph.hpp"
#include "a1slam/solver.hpp"

namespace {

using namespace a1slam;

constexpr int kWindow = 12;
constexpr double kSigmaXy = 0.01, kSigmaTheta = std::numbers::pi / 180.0;

struct Problem {
  PoseGraph initial;
  std::vector<SE2> truth;
};

const Problem& problem(int poses) {
  static std::map<int, Problem> cache;
  Problem& p = cache[poses];
  if (!p.truth.empty()) return p;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double radius = 10.0, step = 0.08;  // 0.8 m/s at 10 Hz around a 63 m loop
  for (int i = 0; i < poses; ++i) {
    const double a = step * i / radius;
    p.truth.emplace_back(radius * std::sin(a), radius * (1.0 - std::cos(a)), a);
  }
  const Eigen::Matrix3d information = information_from_sigmas(kSigmaXy, kSigmaXy, kSigmaTheta);
  const auto measured = [&](int i, int j) {
    return p.truth[i].between(p.truth[j]) *
           SE2(kSigmaXy * noise(rng), kSigmaXy * noise(rng), kSigmaTheta * noise(rng));
  };
  for (int j = 0; j < poses; ++j) {
    const SE2 start = j == 0 ? p.truth[0] : p.initial.pose(j - 1) * measured(j - 1, j);
    p.initial.add_pose(0.1 * j, start, true);
    if (j == 0) {
      p.initial.add_factor(
          {FactorKind::prior, 0, 0, p.truth[0], information_from_sigmas(1e-3, 1e-3, 1e-4)});
    }
    for (int i = std::max(0, j - kWindow); i < j; ++i) {
      p.initial.add_factor({FactorKind::skip, static_cast<std::size_t>(i),
                            static_cast<std::size_t>(j), measured(i, j), information});
    }
  }
  return p;
}

double mean_error_mm(const PoseGraph& g, const std::vector<SE2>& truth, std::size_t from) {
  double sum = 0.0;
  for (std::size_t i = from; i < truth.size(); ++i)
    sum += (g.pose(i).translation() - truth[i].translation()).norm();
  return 1000.0 * sum / static_cast<double>(truth.size() - from);
}

// The skip factor's error as in Factor::error (pose i's frame, angle wrapped), whitened by
// the square root of its information.
struct BetweenCost {
  SE2 measurement;
  Eigen::Matrix3d sqrt_information;
  template <class T>
  bool operator()(const T* a, const T* b, T* residual) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    T e[3] = {c * dx + s * dy - measurement.x(), -s * dx + c * dy - measurement.y(),
              b[2] - a[2] - measurement.theta()};
    e[2] = ceres::atan2(ceres::sin(e[2]), ceres::cos(e[2]));
    for (int r = 0; r < 3; ++r) {
      residual[r] = T(sqrt_information(r, 0)) * e[0] + T(sqrt_information(r, 1)) * e[1] +
                    T(sqrt_information(r, 2)) * e[2];
    }
    return true;
  }
};

struct PriorCost {
  SE2 measurement;
  Eigen::Matrix3d sqrt_information;
  template <class T>
  bool operator()(const T* a, T* residual) const {
    T e[3] = {a[0] - measurement.x(), a[1] - measurement.y(), a[2] - measurement.theta()};
    e[2] = ceres::atan2(ceres::sin(e[2]), ceres::cos(e[2]));
    for (int r = 0; r < 3; ++r) {
      residual[r] = T(sqrt_information(r, 0)) * e[0] + T(sqrt_information(r, 1)) * e[1] +
                    T(sqrt_information(r, 2)) * e[2];
    }
    return true;
  }
};

// Solves `graph` over the poses from `first_free` on with Ceres, the others held constant.
ceres::Solver::Summary solve_with_ceres(PoseGraph& graph, std::size_t first_free, int threads) {
  std::vector<std::array<double, 3>> x(graph.size());
  for (std::size_t i = 0; i < graph.size(); ++i)
    x[i] = {graph.pose(i).x(), graph.pose(i).y(), graph.pose(i).theta()};
  ceres::Problem problem;
  for (const Factor& f : graph.factors()) {
    if (std::max(f.from, f.to) < first_free) continue;
    const Eigen::Matrix3d sqrt_information = Eigen::LLT<Eigen::Matrix3d>(f.information).matrixU();
    if (f.is_prior()) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(
                                   new PriorCost{f.measurement, sqrt_information}),
                               nullptr, x[f.from].data());
    } else {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BetweenCost, 3, 3, 3>(
                                   new BetweenCost{f.measurement, sqrt_information}),
                               nullptr, x[f.from].data(), x[f.to].data());
    }
  }
  for (std::size_t i = 0; i < first_free; ++i) {
    if (problem.HasParameterBlock(x[i].data())) problem.SetParameterBlockConstant(x[i].data());
  }
  ceres::Solver::Options solver;
  const bool small = graph.size() - first_free <= 64;
  solver.linear_solver_type = small ? ceres::DENSE_NORMAL_CHOLESKY : ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver.max_num_iterations = small ? 5 : 200;  // the batch: until it converges
  solver.num_threads = threads;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  for (std::size_t i = first_free; i < graph.size(); ++i)
    graph.set_pose(i, SE2(x[i][0], x[i][1], x[i][2]));
  return summary;
}

// The window case: the last pose just added at a drifted start, the 12 before it already
// solved (here: at the truth), everything older fixed.
PoseGraph window_graph(int poses) {
  const Problem& p = problem(poses);
  PoseGraph g = p.initial;
  for (int i = 0; i + 1 < poses; ++i) g.set_pose(i, p.truth[i]);
  return g;
}

// Times `solve(graph)` (returning its iteration count) on fresh copies of `start`, then reports
// the cost, iterations and error of the poses from `first_free` on.
template <class Solve>
void time_solves(benchmark::State& state, const PoseGraph& start, const Problem& p,
                 std::size_t first_free, Solve solve) {
  PoseGraph g;
  double iterations = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    g = start;
    state.ResumeTiming();
    iterations = solve(g);
  }
  state.counters["cost"] = g.cost();
  state.counters["iterations"] = iterations;
  state.counters["err_mm"] = mean_error_mm(g, p.truth, first_free);
}

std::size_t first_window_pose(int poses) { return static_cast<std::size_t>(poses - kWindow - 1); }

void BM_ours_batch(benchmark::State& state) {
  const Problem& p = problem(static_cast<int>(state.range(0)));
  time_solves(state, p.initial, p, 0, [](PoseGraph& g) {
    return SparseSolver().solve(g, all_poses(g), 30, 1e-6).iterations;
  });
}

void BM_ceres_batch(benchmark::State& state) {
  const Problem& p = problem(static_cast<int>(state.range(0)));
  time_solves(state, p.initial, p, 0,
              [](PoseGraph& g) { return solve_with_ceres(g, 0, 2).iterations.size(); });
}

void BM_ours_window(benchmark::State& state) {
  const int poses = static_cast<int>(state.range(0));
  std::vector<std::size_t> free;
  for (std::size_t i = first_window_pose(poses); i < static_cast<std::size_t>(poses); ++i)
    free.push_back(i);
  time_solves(state, window_graph(poses), problem(poses), free.front(),
              [&](PoseGraph& g) { return DenseSolver().solve(g, free, 5, 1e-6).iterations; });
}

void BM_ceres_window(benchmark::State& state) {
  const int poses = static_cast<int>(state.range(0));
  const std::size_t first = first_window_pose(poses);
  time_solves(state, window_graph(poses), problem(poses), first,
              [first](PoseGraph& g) { return solve_with_ceres(g, first, 1).iterations.size(); });
}

}  // namespace

BENCHMARK(BM_ours_batch)
    ->Name("ours_batch")
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_ceres_batch)
    ->Name("ceres_batch")
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_ours_window)->Name("ours_window")->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ceres_window)->Name("ceres_window")->Arg(1000)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();

#include <gtest/gtest.h>

#include <random>

#include "a1slam/solver.hpp"

namespace a1slam {
namespace {

// A loop of poses with noisy relative measurements and a prior on the first pose.
PoseGraph noisy_loop(std::size_t n, unsigned seed, std::vector<SE2>* truth) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  PoseGraph g;
  truth->clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979 * static_cast<double>(i) / static_cast<double>(n);
    truth->emplace_back(3 * std::cos(a), 3 * std::sin(a), a + 1.5707963);
    g.add_pose(static_cast<double>(i),
               (*truth)[i] * SE2(noise(rng) * 10, noise(rng) * 10, noise(rng) * 5), true);
  }
  g.add_factor({FactorKind::prior, 0, 0, (*truth)[0], information_from_sigmas(1e-3, 1e-3, 1e-3)});
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t d = 1; d <= 2; ++d) {
      const std::size_t j = (i + d) % n;
      const SE2 z =
          (*truth)[i].between((*truth)[j]) * SE2(noise(rng), noise(rng), noise(rng) * 0.1);
      g.add_factor({FactorKind::skip, i, j, z, information_from_sigmas(0.01, 0.01, 0.001)});
    }
  }
  return g;
}

double worst_error(const PoseGraph& g, const std::vector<SE2>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i)
    worst = std::max(worst, (g.pose(i).translation() - truth[i].translation()).norm());
  return worst;
}

TEST(Solver, DenseAndSparseAgreeAndRecoverTheLoop) {
  std::vector<SE2> truth;
  PoseGraph dense_graph = noisy_loop(30, 1, &truth);
  PoseGraph sparse_graph = dense_graph;
  const double before = worst_error(dense_graph, truth);
  const SolveReport d = DenseSolver().solve(dense_graph, all_poses(dense_graph), 20, 1e-9);
  const SolveReport s = SparseSolver().solve(sparse_graph, all_poses(sparse_graph), 20, 1e-9);
  EXPECT_TRUE(d.converged);
  EXPECT_TRUE(s.converged);
  EXPECT_LT(d.final_cost, d.initial_cost);
  EXPECT_GT(before, 0.1);
  EXPECT_LT(worst_error(sparse_graph, truth), 0.03);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(dense_graph.pose(i).x(), sparse_graph.pose(i).x(), 1e-7);
    EXPECT_NEAR(dense_graph.pose(i).theta(), sparse_graph.pose(i).theta(), 1e-7);
  }
}

TEST(Solver, WindowSolveMovesOnlyFreePosesAndUsesKeyframeAnchors) {
  std::vector<SE2> truth;
  PoseGraph g = noisy_loop(20, 2, &truth);
  const SE2 fixed_before = g.pose(3);
  g.set_keyframe(10, false);  // a non-keyframe leaf is not an anchor
  const SolveReport r = DenseSolver().solve(g, {15, 16, 17}, 10, 1e-9);
  EXPECT_EQ(r.variables, 3u);
  // Factors: 13-15, 14-15, 14-16, 15-16, 15-17, 16-17, 16-18, 17-18, 17-19.
  EXPECT_EQ(r.factors, 9u);
  EXPECT_EQ(g.pose(3).x(), fixed_before.x());
  EXPECT_THROW(DenseSolver().solve(g, {99}, 1, 1e-9), std::invalid_argument);
}

TEST(Solver, RobustKernelResistsAWrongFactor) {
  std::vector<SE2> truth;
  PoseGraph g = noisy_loop(24, 3, &truth);
  Factor wrong{FactorKind::loop,
               0,
               12,
               truth[0].between(truth[12]) * SE2(2.0, -1.5, 0.8),
               information_from_sigmas(0.01, 0.01, 0.001),
               RobustKernel::cauchy,
               1.0};
  g.add_factor(wrong);
  SparseSolver().solve(g, all_poses(g), 50, 1e-9);
  EXPECT_LT(worst_error(g, truth), 0.1);
}

}  // namespace
}  // namespace a1slam

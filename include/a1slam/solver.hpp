// solver.hpp — Gauss-Newton on the pose graph over a chosen set of free poses, the others held
// fixed. Two implementations behind one interface: dense for the per-scan fixed-lag window
// (a 13-pose window is a 39×39 system) and sparse for the whole graph.
#pragma once

#include <vector>

#include "a1slam/pose_graph.hpp"

namespace a1slam {

struct SolverSettings {
  int window_iterations = 5;  ///< Gauss-Newton iterations per scan in the window
  int batch_iterations = 30;  ///< Gauss-Newton iterations of a whole-graph solve
  double tolerance = 1e-6;    ///< stop when every update is below this (m, rad)
};

struct SolveReport {
  int iterations = 0;
  bool converged = false;
  double initial_cost = 0.0;  ///< ½ Σ ρ(eᵀ Ω e) over the factors used
  double final_cost = 0.0;
  std::size_t variables = 0;  ///< free poses
  std::size_t factors = 0;    ///< factors used
};

class Solver {
 public:
  virtual ~Solver() = default;
  /// Optimises the poses in `free_poses` (sorted or not; unknown ids are misuse and throw
  /// std::invalid_argument). Uses every factor that touches a free pose and whose other pose
  /// is free or a keyframe (fixed keyframes anchor the window; fixed non-keyframe leaves are
  /// left out); loop factors only when every pose is free. With no prior and no fixed pose in
  /// reach, the gauge is held by damping.
  virtual SolveReport solve(PoseGraph& graph, const std::vector<std::size_t>& free_poses,
                            int max_iterations, double tolerance) const = 0;
};

class DenseSolver final : public Solver {
 public:
  SolveReport solve(PoseGraph& graph, const std::vector<std::size_t>& free_poses,
                    int max_iterations, double tolerance) const override;
};

class SparseSolver final : public Solver {
 public:
  SolveReport solve(PoseGraph& graph, const std::vector<std::size_t>& free_poses,
                    int max_iterations, double tolerance) const override;
};

/// 0, 1, …, graph.size() − 1.
std::vector<std::size_t> all_poses(const PoseGraph& graph);

}  // namespace a1slam

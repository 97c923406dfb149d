#include "a1slam/solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace a1slam {

namespace {

// Relative damping on the diagonal: holds the gauge when nothing anchors the poses and keeps
// the system positive definite, too small to bias a well-posed solve.
constexpr double kDamping = 1e-9;

// A relative change of the cost below this is rounding noise: the solve has converged.
constexpr double kNegligible = 1e-9;

struct Problem {
  std::vector<std::size_t> free;     // sorted pose ids
  std::vector<std::size_t> factors;  // ids of the factors used

  int slot(std::size_t pose) const {
    const auto it = std::lower_bound(free.begin(), free.end(), pose);
    return it != free.end() && *it == pose ? static_cast<int>(it - free.begin()) : -1;
  }
};

Problem make_problem(const PoseGraph& graph, std::vector<std::size_t> free) {
  Problem p;
  std::sort(free.begin(), free.end());
  free.erase(std::unique(free.begin(), free.end()), free.end());
  if (!free.empty() && free.back() >= graph.size())
    throw std::invalid_argument("Solver: unknown pose id");
  p.free = std::move(free);
  if (p.free.size() == graph.size()) {
    p.factors.resize(graph.factors().size());
    std::iota(p.factors.begin(), p.factors.end(), std::size_t{0});
    return p;
  }
  for (std::size_t pose : p.free) {
    for (std::size_t id : graph.factors_of(pose)) {
      const Factor& f = graph.factors()[id];
      // A loop closure ties the window to poses far back: solved with the whole graph, never
      // pulled on by a window solve that holds the old end fixed.
      if (f.kind == FactorKind::loop) continue;
      const std::size_t other = f.from == pose ? f.to : f.from;
      if (p.slot(other) >= 0 || graph.keyframe(other)) p.factors.push_back(id);
    }
  }
  std::sort(p.factors.begin(), p.factors.end());
  p.factors.erase(std::unique(p.factors.begin(), p.factors.end()), p.factors.end());
  return p;
}

// Builds the normal equations H δ = −b over the free poses; `add_block(row, col, block)` adds a
// 3×3 block of H. Returns the cost ½ Σ ρ.
template <class AddBlock>
double linearize(const PoseGraph& graph, const Problem& p, Eigen::VectorXd* b, AddBlock add_block) {
  b->setZero(static_cast<Eigen::Index>(3 * p.free.size()));
  double cost = 0.0;
  for (std::size_t id : p.factors) {
    const Factor& f = graph.factors()[id];
    Eigen::Matrix3d d_i, d_j;
    const Eigen::Vector3d e = f.error(graph.pose(f.from), graph.pose(f.to), &d_i, &d_j);
    const double s = e.dot(f.information * e);
    cost += 0.5 * robust_cost(f.kernel, f.kernel_width, s);
    const Eigen::Matrix3d omega = robust_weight(f.kernel, f.kernel_width, s) * f.information;
    const int si = p.slot(f.from);
    const int sj = f.is_prior() ? -1 : p.slot(f.to);
    const Eigen::Matrix3d a_i = d_i.transpose() * omega;  // Jᵢᵀ Ω
    if (si >= 0) {
      add_block(si, si, a_i * d_i);
      b->segment<3>(3 * si) += a_i * e;
    }
    if (sj >= 0) {  // never for a prior, whose d_j is not set
      const Eigen::Matrix3d a_j = d_j.transpose() * omega;
      add_block(sj, sj, a_j * d_j);
      b->segment<3>(3 * sj) += a_j * e;
      if (si >= 0) {
        const Eigen::Matrix3d cross = a_i * d_j;
        add_block(si, sj, cross);
        add_block(sj, si, cross.transpose());
      }
    }
  }
  return cost;
}

double problem_cost(const PoseGraph& graph, const Problem& p) {
  double cost = 0.0;
  for (std::size_t id : p.factors) {
    const Factor& f = graph.factors()[id];
    const Eigen::Vector3d e = f.error(graph.pose(f.from), graph.pose(f.to));
    cost += 0.5 * robust_cost(f.kernel, f.kernel_width, e.dot(f.information * e));
  }
  return cost;
}

void apply(PoseGraph& graph, const Problem& p, const Eigen::VectorXd& delta, double scale) {
  for (std::size_t k = 0; k < p.free.size(); ++k) {
    const SE2& x = graph.pose(p.free[k]);
    const auto d = delta.segment<3>(static_cast<Eigen::Index>(3 * k)) * scale;
    graph.set_pose(p.free[k], SE2(x.x() + d.x(), x.y() + d.y(), x.theta() + d.z()));
  }
}

// Gauss-Newton with step halving when a step raises the cost. `solve_linear(δ, cost, gain)`
// builds and solves the system at the current poses, returning δ, the cost there and the
// decrease the linear model predicts for δ (½ δᵀHδ); so each iteration linearises once, and
// the cost a step reached is known at the next linearisation.
template <class SolveLinear>
SolveReport gauss_newton(PoseGraph& graph, const Problem& p, int max_iterations, double tolerance,
                         SolveLinear solve_linear) {
  SolveReport report;
  report.variables = p.free.size();
  report.factors = p.factors.size();
  if (p.free.empty() || p.factors.empty()) {
    report.converged = true;
    return report;
  }
  std::vector<SE2> accepted(p.free.size());  // the poses of the best point so far
  Eigen::VectorXd step;                      // the step last taken from there, unscaled
  double scale = 1.0;
  bool unchecked = false;  // a step was taken whose cost no linearisation has seen yet
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::VectorXd delta;
    double cost = 0.0, gain = 0.0;
    const bool solved = solve_linear(&delta, &cost, &gain);
    unchecked = false;
    ++report.iterations;
    if (it == 0) report.initial_cost = report.final_cost = cost;
    if (it > 0 && cost > report.final_cost * (1.0 + 1e-12)) {
      // The last step raised the cost: back to the best point, and half the step.
      for (std::size_t k = 0; k < p.free.size(); ++k) graph.set_pose(p.free[k], accepted[k]);
      scale *= 0.5;
      if (scale < 1e-3) break;
      apply(graph, p, step, scale);
      unchecked = true;
      continue;
    }
    // Converged when the step is negligible, when the next one would gain (or the last one
    // gained) next to nothing (large graphs reach rounding noise before every update is below
    // an absolute tolerance).
    const bool stalled = it > 0 && report.final_cost - cost <= kNegligible * report.final_cost;
    report.final_cost = cost;
    if (!solved) break;
    if (stalled || gain <= kNegligible * cost || delta.cwiseAbs().maxCoeff() < tolerance) {
      report.converged = true;
      break;
    }
    for (std::size_t k = 0; k < p.free.size(); ++k) accepted[k] = graph.pose(p.free[k]);
    step = std::move(delta);
    scale = 1.0;
    apply(graph, p, step, scale);
    unchecked = true;
  }
  if (unchecked) {  // out of iterations right after a step: keep it only if it helped
    const double cost = problem_cost(graph, p);
    if (cost > report.final_cost) {
      for (std::size_t k = 0; k < p.free.size(); ++k) graph.set_pose(p.free[k], accepted[k]);
    } else {
      report.final_cost = cost;
    }
  }
  return report;
}

}  // namespace

std::vector<std::size_t> all_poses(const PoseGraph& graph) {
  std::vector<std::size_t> ids(graph.size());
  std::iota(ids.begin(), ids.end(), std::size_t{0});
  return ids;
}

SolveReport DenseSolver::solve(PoseGraph& graph, const std::vector<std::size_t>& free_poses,
                               int max_iterations, double tolerance) const {
  const Problem p = make_problem(graph, free_poses);
  const auto n = static_cast<Eigen::Index>(3 * p.free.size());
  return gauss_newton(
      graph, p, max_iterations, tolerance, [&](Eigen::VectorXd* delta, double* cost, double* gain) {
        Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
        Eigen::VectorXd b;
        *cost = linearize(graph, p, &b, [&](int r, int c, const Eigen::Matrix3d& block) {
          h.block<3, 3>(3 * r, 3 * c) += block;
        });
        h.diagonal() += kDamping * (h.diagonal().array() + 1.0).matrix();
        const Eigen::LLT<Eigen::MatrixXd> llt(
            h);  // positive definite with the damping; no pivoting needed
        if (llt.info() != Eigen::Success) return false;
        *delta = llt.solve(-b);
        *gain = -0.5 * b.dot(*delta);
        return delta->allFinite();
      });
}

namespace {

// The lower triangle of the sparse normal matrix, 3×3 blocks, its pattern fixed once per solve
// from the factors: each linearisation adds into the stored values in place, instead of
// building (and sorting) millions of triplets per iteration.
class LowerBlockMatrix {
 public:
  LowerBlockMatrix(const PoseGraph& graph, const Problem& p) {
    const auto n = static_cast<Eigen::Index>(3 * p.free.size());
    std::vector<std::pair<int, int>> blocks;  // (block row, block column), row >= column
    blocks.reserve(p.free.size() + p.factors.size());
    for (std::size_t k = 0; k < p.free.size(); ++k)
      blocks.emplace_back(static_cast<int>(k), static_cast<int>(k));
    for (std::size_t id : p.factors) {
      const Factor& f = graph.factors()[id];
      const int si = p.slot(f.from), sj = f.is_prior() ? -1 : p.slot(f.to);
      if (si >= 0 && sj >= 0 && si != sj) blocks.emplace_back(std::max(si, sj), std::min(si, sj));
    }
    std::sort(blocks.begin(), blocks.end());
    blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
    std::vector<Eigen::Triplet<double>> zeros;
    zeros.reserve(9 * blocks.size());
    for (const auto& [r, c] : blocks) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          if (3 * r + i >= 3 * c + j) zeros.emplace_back(3 * r + i, 3 * c + j, 0.0);
        }
      }
    }
    matrix_.resize(n, n);
    matrix_.setFromTriplets(zeros.begin(), zeros.end());
    matrix_.makeCompressed();
  }

  void set_zero() { std::fill(matrix_.valuePtr(), matrix_.valuePtr() + matrix_.nonZeros(), 0.0); }
  /// Adds block (r, c) of the full matrix; blocks above the diagonal are skipped (their
  /// transposes arrive as (c, r)).
  void add(int r, int c, const Eigen::Matrix3d& block) {
    if (r < c) return;
    for (int j = 0; j < 3; ++j) {
      const int column = 3 * c + j;
      const int* rows = matrix_.innerIndexPtr();
      const int begin = matrix_.outerIndexPtr()[column], end = matrix_.outerIndexPtr()[column + 1];
      const int first_row = r == c ? column : 3 * r;  // the diagonal block's lower part only
      const int at = static_cast<int>(std::lower_bound(rows + begin, rows + end, first_row) - rows);
      for (int row = first_row; row < 3 * r + 3; ++row)
        matrix_.valuePtr()[at + row - first_row] += block(row - 3 * r, j);
    }
  }
  /// Adds `relative` times (diagonal + 1) to the diagonal: the first stored entry of each column.
  void damp(double relative) {
    for (Eigen::Index j = 0; j < matrix_.cols(); ++j) {
      double& d = matrix_.valuePtr()[matrix_.outerIndexPtr()[j]];
      d += relative * (d + 1.0);
    }
  }
  const Eigen::SparseMatrix<double>& matrix() const { return matrix_; }

 private:
  Eigen::SparseMatrix<double> matrix_;
};

}  // namespace

SolveReport SparseSolver::solve(PoseGraph& graph, const std::vector<std::size_t>& free_poses,
                                int max_iterations, double tolerance) const {
  const Problem p = make_problem(graph, free_poses);
  LowerBlockMatrix h(graph, p);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt;
  ldlt.analyzePattern(h.matrix());
  return gauss_newton(
      graph, p, max_iterations, tolerance, [&](Eigen::VectorXd* delta, double* cost, double* gain) {
        h.set_zero();
        Eigen::VectorXd b;
        *cost = linearize(graph, p, &b,
                          [&](int r, int c, const Eigen::Matrix3d& block) { h.add(r, c, block); });
        h.damp(kDamping);
        ldlt.factorize(h.matrix());
        if (ldlt.info() != Eigen::Success) return false;
        *delta = ldlt.solve(-b);
        *gain = -0.5 * b.dot(*delta);
        return delta->allFinite();
      });
}

}  // namespace a1slam

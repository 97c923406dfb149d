#include "a1slam/global_optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "settings_check.hpp"

namespace a1slam {

namespace {

double squared_error(const PoseGraph& graph, const Factor& f) {
  const Eigen::Vector3d e = f.error(graph.pose(f.from), graph.pose(f.to));
  return e.dot(f.information * e);
}

void accumulate(const SolveReport& stage, SolveReport* total) {
  if (total->iterations == 0) total->initial_cost = stage.initial_cost;
  total->iterations += stage.iterations;
  total->final_cost = stage.final_cost;
  total->converged = stage.converged;
  total->variables = stage.variables;
  total->factors = stage.factors;
}

}  // namespace

void validate(const GlobalSettings& s) {
  using settings_check::non_negative;
  using settings_check::positive;
  using settings_check::require;
  require(positive(s.loop_kernel_width), "global.loop_kernel_width", "must be > 0");
  require(s.gnc_step > 1.0 && std::isfinite(s.gnc_step), "global.gnc_step", "must be > 1");
  require(s.stage_iterations >= 1, "global.stage_iterations", "must be >= 1");
  require(settings_check::unit_interval(s.outlier_weight), "global.outlier_weight",
          "must be in 0..1");
  require(positive(s.chain_sigma_xy), "global.chain_sigma_xy", "must be > 0");
  require(non_negative(s.chain_sigma_xy_per_m), "global.chain_sigma_xy_per_m", "must be >= 0");
  require(positive(s.chain_sigma_theta_deg), "global.chain_sigma_theta_deg", "must be > 0");
  require(non_negative(s.chain_sigma_theta_per_rad), "global.chain_sigma_theta_per_rad",
          "must be >= 0");
  require(s.weak_link_registrations >= 0, "global.weak_link_registrations", "must be >= 0");
  require(s.weak_link_scale >= 1.0 && std::isfinite(s.weak_link_scale), "global.weak_link_scale",
          "must be >= 1");
  require(non_negative(s.background_lag), "global.background_lag", "must be >= 0");
}

GlobalOptimizer::GlobalOptimizer(const GlobalSettings& settings, const SolverSettings& solver)
    : settings_(settings), solver_(solver) {
  validate(settings_);
}

double GlobalOptimizer::loop_weight(const PoseGraph& graph, std::size_t id) const {
  return robust_weight(RobustKernel::dcs, settings_.loop_kernel_width,
                       squared_error(graph, graph.factors().at(id)));
}

GlobalReport GlobalOptimizer::optimize(PoseGraph& graph, std::size_t first_new_factor) const {
  GlobalReport report;
  const double final_width = settings_.loop_kernel_width;
  const double final_phi = final_width * final_width;
  // Each new closure starts inside DCS's quadratic zone (Φ at its own error), so a drift of
  // metres can be closed at all; its Φ then shrinks by gnc_step per stage to the final one.
  std::vector<std::pair<std::size_t, double>> graduated;  // (factor id, starting Φ)
  std::vector<std::size_t> loops;
  for (std::size_t id = 0; id < graph.factors().size(); ++id) {
    const Factor& f = graph.factors()[id];
    if (f.kind != FactorKind::loop) continue;
    loops.push_back(id);
    const double phi = squared_error(graph, f);
    if (id >= first_new_factor && phi > final_phi) graduated.emplace_back(id, phi);
  }
  report.loops = loops.size();
  const std::vector<std::size_t> poses = all_poses(graph);
  for (double shrink = 1.0;; shrink *= settings_.gnc_step) {
    bool wider = false;
    for (const auto& [id, phi] : graduated) {
      const double stage_phi = std::max(final_phi, phi / shrink);
      wider = wider || stage_phi > final_phi;
      graph.set_kernel(id, RobustKernel::dcs, std::sqrt(stage_phi));
    }
    if (!wider) break;
    accumulate(sparse_.solve(graph, poses, settings_.stage_iterations, solver_.tolerance),
               &report.solve);
    ++report.stages;
  }
  for (const std::size_t id : loops) graph.set_kernel(id, RobustKernel::dcs, final_width);
  accumulate(sparse_.solve(graph, poses, solver_.batch_iterations, solver_.tolerance),
             &report.solve);
  ++report.stages;
  for (const std::size_t id : loops)
    report.outliers += loop_weight(graph, id) < settings_.outlier_weight ? 1 : 0;
  return report;
}

SolveReport GlobalOptimizer::solve_between(PoseGraph& graph,
                                           const std::vector<std::size_t>& kept) const {
  std::vector<std::size_t> between;
  between.reserve(graph.size());
  auto next_kept = kept.begin();
  for (std::size_t pose = 0; pose < graph.size(); ++pose) {
    if (next_kept != kept.end() && *next_kept == pose) {
      ++next_kept;
    } else {
      between.push_back(pose);
    }
  }
  return sparse_.solve(graph, between, solver_.batch_iterations, solver_.tolerance);
}

GlobalReport GlobalOptimizer::optimize_kept(PoseGraph& graph, const std::vector<std::size_t>& kept,
                                            std::size_t first_new_factor) const {
  std::vector<std::size_t> loop_ids;
  for (std::size_t id = 0; id < graph.factors().size(); ++id)
    if (graph.factors()[id].kind == FactorKind::loop) loop_ids.push_back(id);
  KeptProblem problem = copy_kept(graph, kept, loop_ids, first_new_factor);
  const GlobalReport report = solve(problem);
  apply(problem, graph);
  return report;
}

std::vector<bool> GlobalOptimizer::weak_keyframes(const PoseGraph& graph) const {
  const auto limit = static_cast<std::size_t>(settings_.weak_link_registrations);
  std::vector<bool> weak(graph.size(), false);
  // Only keyframes: later scans register against them alone, so they carry the path (a scan
  // standing still has no factors at all). The first keyframes had no more to register with.
  std::size_t keyframes = 0;
  for (std::size_t pose = 0; pose < graph.size(); ++pose) {
    if (!graph.keyframe(pose) || keyframes++ <= limit) continue;
    std::size_t registrations = 0;
    bool odometry = false;
    for (const std::size_t f : graph.factors_of(pose)) {
      const Factor& factor = graph.factors()[f];
      if (factor.to != pose) continue;
      registrations += factor.kind == FactorKind::skip ? 1 : 0;
      odometry = odometry || factor.kind == FactorKind::odometry;
    }
    weak[pose] = !odometry && registrations <= limit;
  }
  return weak;
}

KeptProblem GlobalOptimizer::copy_kept(const PoseGraph& graph, std::vector<std::size_t> kept,
                                       const std::vector<std::size_t>& loop_ids,
                                       std::size_t first_new_factor) const {
  if (kept.empty() || kept.front() != 0)
    throw std::invalid_argument("GlobalOptimizer::copy_kept: the first pose must be kept");
  KeptProblem problem;
  PoseGraph& reduced = problem.reduced;
  problem.graph_poses = graph.size();
  std::vector<std::size_t> slot(graph.size(), kept.size());  // full pose id -> reduced id
  for (std::size_t i = 0; i < kept.size(); ++i) {
    slot[kept[i]] = reduced.add_pose(graph.time(kept[i]), graph.pose(kept[i]), true);
    problem.copied.push_back(graph.pose(kept[i]));
  }
  Factor anchor;
  anchor.kind = FactorKind::prior;
  anchor.measurement = graph.pose(0);
  anchor.information = information_from_sigmas(1e-4, 1e-4, 1e-5);
  reduced.add_factor(anchor);
  const std::vector<bool> weak = weak_keyframes(graph);
  for (std::size_t i = 0; i + 1 < kept.size(); ++i) {
    Factor link;
    link.kind = FactorKind::skip;
    link.from = i;
    link.to = i + 1;
    link.measurement = graph.pose(kept[i]).between(graph.pose(kept[i + 1]));
    const double apart = link.measurement.translation().norm();
    const double turned = std::abs(link.measurement.theta());
    const double sigma_xy = settings_.chain_sigma_xy + settings_.chain_sigma_xy_per_m * apart;
    const double sigma_theta =
        settings_.chain_sigma_theta_deg * kRadPerDeg + settings_.chain_sigma_theta_per_rad * turned;
    const bool weak_step = std::any_of(weak.begin() + static_cast<std::ptrdiff_t>(kept[i] + 1),
                                       weak.begin() + static_cast<std::ptrdiff_t>(kept[i + 1] + 1),
                                       [](bool w) { return w; });
    const double scale = weak_step ? settings_.weak_link_scale : 1.0;
    link.information =
        information_from_sigmas(scale * sigma_xy, scale * sigma_xy, scale * sigma_theta);
    reduced.add_factor(link);
  }
  problem.first_graduated = reduced.factors().size();
  for (const std::size_t id : loop_ids) {
    Factor f = graph.factors().at(id);
    if (slot[f.from] == kept.size() || slot[f.to] == kept.size()) continue;
    if (id < first_new_factor) ++problem.first_graduated;
    f.from = slot[f.from];
    f.to = slot[f.to];
    reduced.add_factor(f);
    problem.loop_ids.push_back(id);
  }
  problem.kept = std::move(kept);
  return problem;
}

GlobalReport GlobalOptimizer::solve(KeptProblem& problem) const {
  return optimize(problem.reduced, problem.first_graduated);
}

void GlobalOptimizer::apply(const KeptProblem& problem, PoseGraph& graph) {
  const std::vector<std::size_t>& kept = problem.kept;
  std::size_t k = 0;
  SE2 correction;
  for (std::size_t pose = 0; pose < graph.size(); ++pose) {
    if (k < kept.size() && kept[k] == pose) {
      correction = problem.reduced.pose(k) * problem.copied[k].inverse();
      ++k;
    }
    // Rebuilt from x, y and θ: SE2 composes its cached cos/sin without renormalising, and
    // correction · old uses the old pose's twice (once through the inverse); a reduced solve
    // that converges at once hands the kept poses back as they came, so the rounding compounds
    // solve after solve (×377 on intel-rawodom, a map spanning kilometres).
    const SE2 moved = correction * graph.pose(pose);
    graph.set_pose(pose, SE2(moved.x(), moved.y(), moved.theta()));
  }
  const std::vector<Factor>& solved = problem.reduced.factors();
  const std::size_t first_loop = solved.size() - problem.loop_ids.size();
  for (std::size_t i = 0; i < problem.loop_ids.size(); ++i) {
    const Factor& f = solved[first_loop + i];
    graph.set_kernel(problem.loop_ids[i], f.kernel, f.kernel_width);
  }
}

}  // namespace a1slam

// global_optimizer.hpp — the whole pose graph solved with its loop closures, so that one false
// closure cannot bend the map: loop factors carry Dynamic Covariance Scaling, reached by
// graduated non-convexity (Yang et al., RA-L 2020). Every closure first counts in full (the
// convex problem a drift of metres needs to be closed at all); the kernel then narrows stage
// by stage, and closures that disagree with the rest of the graph lose their weight.
#pragma once

#include <cstddef>
#include <vector>

#include "a1slam/pose_graph.hpp"
#include "a1slam/solver.hpp"

namespace a1slam {

struct GlobalSettings {
  /// Sigmas of a loop factor's error at which DCS starts to scale it down (Φ = width²).
  double loop_kernel_width = 3.0;
  double gnc_step = 4.0;     ///< Φ shrinks by this factor from stage to stage (> 1)
  int stage_iterations = 3;  ///< Gauss-Newton iterations per stage before the last
  /// A loop closure weighed below this after the solve (0..1) is counted as rejected by the
  /// back end: it stays in the graph, pulling with that weight.
  double outlier_weight = 0.5;
  /// The solves after closures run on the kept keyframes alone, linked in order by their
  /// current relative estimates with these sigmas (the scans between follow their keyframe);
  /// the whole graph is solved at the end. m, plus chain_sigma_xy_per_m per m apart:
  double chain_sigma_xy = 0.005;
  double chain_sigma_xy_per_m = 0.02;
  double chain_sigma_theta_deg = 0.05;  ///< deg, plus chain_sigma_theta_per_rad per rad turned
  double chain_sigma_theta_per_rad = 0.01;
  /// A link over a keyframe registered against at most this many window keyframes, with no
  /// odometry, is a step the front end was unsure of (a wide search's guess, a motion-only
  /// scan; not the run's first keyframes, which had no more to register with): its
  /// sigmas are weak_link_scale times larger, so that closures bend the path there instead of
  /// spreading the error over the whole loop (scale 1: every link alike). Together with place
  /// closures fhw from scans alone 12.3 -> 0.71 m APE; place closures alone 11.8. Two made a
  /// hinge of fhw's scan 22 (two registrations, both right), where the closures undoing its
  /// spin 150 scans later shifted the rest by 3.5 m; one: medians over five voxel sizes intel
  /// 0.22 -> 0.13 m APE, worst fhw 1.12 -> 0.80, acapulco 0.45 -> 0.28 (none: aces and fhw
  /// broken by 2-4 m at one size).
  int weak_link_registrations = 1;
  double weak_link_scale = 20.0;
  /// Solve after closures on a thread of its own, on a snapshot of the kept keyframes, so the
  /// per-scan pose does not wait for it; when it is taken in, every pose, the window and the online
  /// pose with them, moves by its kept keyframe's correction. The loop closer's candidates are
  /// verified on a thread of their own too, their closures added to the graph by a later scan.
  /// false: both at once on the scan's thread.
  bool background = true;
  /// s of the scans' time: a background search or solve is taken into the graph by the first
  /// scan at least this long after the one that started it, waited for there if it still
  /// runs and never taken before, so that a run gives the same result on any machine at any
  /// speed (live, only a search or solve that takes longer than this delays a scan). 0: by the
  /// first scan after it ends, never waited for (the result then depends on the machine). 2 s
  /// is 20 scans of a 10 Hz scanner (time for a search's milliseconds beside the front end
  /// at 200x real time) and the next scan of a log of keyframes seconds apart.
  double background_lag = 2.0;
};

struct GlobalReport {
  SolveReport solve;         ///< iterations summed over the stages; costs of the last
  int stages = 0;            ///< graduated stages, the last (full kernel) included
  std::size_t loops = 0;     ///< loop factors in the graph
  std::size_t outliers = 0;  ///< of those, weighed below outlier_weight
};

/// Throws std::invalid_argument naming the bad field.
void validate(const GlobalSettings& settings);

/// The kept keyframes' problem copied out of the graph: solved on its own (on any thread) while
/// the graph grows on, then carried back into it as one correction per kept keyframe.
struct KeptProblem {
  /// The kept poses linked in order by their relative estimates, with the loop factors
  /// between them.
  PoseGraph reduced;
  std::vector<std::size_t> kept;      ///< their ids in the full graph, sorted, the first 0
  std::vector<SE2> copied;            ///< their estimates when copied
  std::vector<std::size_t> loop_ids;  ///< full-graph ids of the reduced graph's loop factors
  std::size_t first_graduated = 0;    ///< reduced factor id from which loops are graduated
  std::size_t graph_poses = 0;        ///< poses in the full graph when copied
};

class GlobalOptimizer {
 public:
  GlobalOptimizer(const GlobalSettings& settings, const SolverSettings& solver);
  /// Solves every pose of `graph`. Loop factors from id `first_new_factor` on are graduated:
  /// admitted in full, then narrowed stage by stage; older ones, judged by an earlier solve,
  /// keep the final kernel (DCS with loop_kernel_width), as every loop factor does at the end.
  GlobalReport optimize(PoseGraph& graph, std::size_t first_new_factor = 0) const;
  /// The same on a reduced graph: the poses `kept` (sorted, the first pose among them) linked in
  /// order by their relative estimates, with the loop factors between them; every other pose
  /// then moves with the kept pose before it. Far cheaper than optimize() on long runs.
  /// copy_kept, solve and apply in one.
  GlobalReport optimize_kept(PoseGraph& graph, const std::vector<std::size_t>& kept,
                             std::size_t first_new_factor) const;
  /// The reduced problem of optimize_kept with the loop factors `loop_ids` (those of them
  /// between kept poses are used); std::invalid_argument unless kept starts with pose 0.
  KeptProblem copy_kept(const PoseGraph& graph, std::vector<std::size_t> kept,
                        const std::vector<std::size_t>& loop_ids,
                        std::size_t first_new_factor) const;
  /// Solves the reduced problem (touches nothing else: safe on another thread).
  GlobalReport solve(KeptProblem& problem) const;
  /// Moves every pose of `graph` by the correction of the kept pose at or before it (poses
  /// added since the copy by the newest kept one's) and sets the loop factors' kernels as
  /// solved. The graph may have grown and its estimates moved since the copy: each pose keeps
  /// what changed it since.
  static void apply(const KeptProblem& problem, PoseGraph& graph);
  /// Solves every pose that is not in `kept` (sorted) with the kept ones held: skip, odometry
  /// and motion factors only (loop factors join kept poses). After optimize_kept, the scans
  /// between keyframes settle onto them.
  SolveReport solve_between(PoseGraph& graph, const std::vector<std::size_t>& kept) const;
  /// The weight DCS gives loop factor `id` at the graph's current poses (0..1).
  double loop_weight(const PoseGraph& graph, std::size_t id) const;

 private:
  /// For each pose, whether it is a keyframe global.weak_link_registrations calls weak.
  std::vector<bool> weak_keyframes(const PoseGraph& graph) const;

  GlobalSettings settings_;
  SolverSettings solver_;
  SparseSolver sparse_;
};

}  // namespace a1slam

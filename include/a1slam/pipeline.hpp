// pipeline.hpp — the SLAM system as one object: scans (and optional odometry and gyro) in,
// poses out. Each scan is preprocessed once, registered against every keyframe of the
// sliding window in parallel, added to the pose graph as skip factors and the window solved,
// so its pose is known right away; optimize_all() re-solves the whole graph. The CLI, the
// ROS node and the tests all drive this same object.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "a1slam/config.hpp"
#include "a1slam/factor_policy.hpp"
#include "a1slam/frontend.hpp"
#include "a1slam/global_optimizer.hpp"
#include "a1slam/loop_closure.hpp"
#include "a1slam/motion_model.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/parallel.hpp"
#include "a1slam/pose_graph.hpp"
#include "a1slam/scan.hpp"
#include "a1slam/sliding_window.hpp"
#include "a1slam/solver.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam {

/// Wall-clock time spent on one scan, by stage (µs).
struct ScanTimings {
  double preprocess = 0.0;
  double registration = 0.0;
  double solve = 0.0;
  double total = 0.0;
};

/// Why a scan was not used.
enum class ScanRejection : std::uint8_t {
  none,
  bad_timestamp,             ///< not finite
  timestamp_not_increasing,  ///< not after the last used scan's
  too_few_points,            ///< fewer usable points than gicp.min_points
};
const char* to_string(ScanRejection rejection);

/// What became of one scan's registrations against the window.
struct RegistrationCounts {
  std::size_t total = 0;
  std::size_t factors = 0;     ///< skip factors made
  std::size_t degenerate = 0;  ///< degenerate: dropped, or with odometry a skip_beside_odometry
  std::size_t poor_fit = 0;    ///< dropped for fitness above factors.max_fitness
  std::size_t iterations = 0;  ///< GICP iterations, all of them
  double fitness_sum = 0.0;    ///< m, fitness summed over the registrations that made factors
  std::map<RegistrationStatus, std::size_t> failed;  ///< by status
};

struct ScanResult {
  bool accepted = false;  ///< false: the scan was not used, see `rejection`
  ScanRejection rejection = ScanRejection::none;
  std::string rejection_detail;  ///< the reason with its numbers, for messages
  std::size_t pose = 0;          ///< pose id in the graph
  double timestamp = 0.0;        ///< s, start of the sweep
  SE2 T_world_scan;              ///< estimate right after this scan (the online pose)
  /// Covariance of that pose over (x, y, θ), world frame, with the window held fixed (a lower
  /// bound); zero if the pose is not constrained in every direction.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::shared_ptr<const PreparedScan> scan;  ///< the prepared (deskewed) scan, sensor frame
  bool keyframe = false;
  RegistrationCounts registrations;  ///< against the window's keyframes
  Anchor anchor = Anchor::none;      ///< how the scan was placed before the window registered it
  CorrelativeOutcome correlative = CorrelativeOutcome::not_run;
  bool redeskewed = false;  ///< deskewed again with the motion the anchor registration measured
  bool turn_hypothesis =
      false;  ///< registered under a turn-rate hypothesis (most of the window failed otherwise)
  bool motion_only = false;  ///< no registration made a factor: held by the motion model alone
  /// Every registration degenerate: along their free direction the pose follows the measured
  /// velocity (frontend.velocity_registrations).
  bool held = false;
  /// Within window.still_* of the newest keyframe: no keyframe, and its factors not kept.
  bool standing_still = false;
  /// s; the sweep time given to a 360° scan without beam timing (0: none was needed)
  double inferred_sweep_time = 0.0;
  bool kept = false;  ///< kept beyond the window (for loop closures and the map)
  /// Loop closures added to the graph with this scan: found for it, or for a kept keyframe
  /// before it by a search in the background (global.background; see Pipeline::loop_stats())
  std::size_t loop_closures = 0;
  /// A global solve was carried into the graph with this scan: every pose moved (a user of the
  /// whole trajectory or the map redraws it).
  bool corrected = false;
  ScanTimings timings;
};

/// One used scan in brief, as the run report plots it.
struct ScanRecord {
  double time = 0.0;  ///< s, start of the sweep
  ScanTimings timings;
  std::uint32_t registrations = 0;  ///< against the window's keyframes
  std::uint32_t factors = 0;        ///< skip factors made
  std::uint32_t iterations = 0;     ///< GICP iterations, all registrations
  double fitness = 0.0;  ///< m, mean fitness of the registrations that made factors (0: none)
  Anchor anchor = Anchor::none;
  bool keyframe = false;
  bool motion_only = false;
  bool turn_hypothesis = false;
  std::uint32_t loop_closures = 0;
  /// Placed by a recovery: the correlative matcher, a yaw search or a turn-rate hypothesis.
  bool recovered() const {
    return anchor == Anchor::correlative || anchor == Anchor::yaw_search || turn_hypothesis;
  }
};

/// Totals over a run, counted from the scans' results.
struct PipelineStats {
  std::size_t scans = 0;     ///< given to add_scan
  std::size_t accepted = 0;  ///< used
  std::size_t keyframes = 0;
  RegistrationCounts registrations;               ///< all window registrations
  std::map<ScanRejection, std::size_t> rejected;  ///< scans by reason
  std::map<Anchor, std::size_t> anchors;          ///< accepted scans by how they were placed
  std::map<CorrelativeOutcome, std::size_t> correlative;  ///< correlative matcher runs by outcome
  std::size_t redeskews = 0;
  std::size_t motion_only = 0;
  std::size_t standing_still = 0;   ///< scans that had not moved from the newest keyframe
  std::size_t odometry_jumps = 0;   ///< odometry steps faster than any robot, not used
  std::size_t imu_ignored = 0;      ///< gyro samples not finite, out of order or beyond any gyro
  std::size_t turn_hypotheses = 0;  ///< scans registered under a turn-rate hypothesis
  std::size_t held = 0;  ///< scans that followed the measured velocity along a free direction
  std::size_t window_iterations = 0;  ///< Gauss-Newton iterations of the window solves
  std::size_t inferred_sweeps = 0;    ///< 360° scans deskewed over the median scan period
  double inferred_sweep_time = 0.0;   ///< s, the last such period
  std::size_t kept_keyframes = 0;     ///< kept beyond the window
  std::size_t global_solves = 0;      ///< whole-graph solves after closures (optimize_all too)
  double global_seconds = 0.0;        ///< wall time of those solves
  /// Most scans added between a background solve's copy of the graph and its correction.
  std::size_t global_lag_scans = 0;
  GlobalReport last_global;         ///< the newest whole-graph solve
  std::vector<ScanRecord> records;  ///< per accepted scan, in order

  /// Adds one scan's result.
  void count(const ScanResult& result);
};

/// Everything a pipeline carries from one scan to the next: what a session file keeps, so that
/// a run can go on where it stopped.
struct PipelineState {
  PoseGraph graph;
  std::vector<Keyframe> window;  ///< oldest first
  MotionState motion;
  LoopCloserState loops;
  Trajectory online;                      ///< from the session's first pose (motion.session_start)
  PipelineStats stats;                    ///< of the current session
  std::size_t judged_factors = 0;         ///< factors before this id took part in a global solve
  std::vector<std::size_t> loop_factors;  ///< ids of the loop factors, in order
  bool global_solve_due = false;          ///< a global solve was asked for and not yet done
};

class Pipeline {
 public:
  /// Validates the config (std::invalid_argument naming the field).
  explicit Pipeline(SlamConfig config);
  /// Goes on from a saved state (made with the same config: the config is not in it). Throws
  /// std::invalid_argument when the parts of the state do not fit together (a pose id beyond
  /// the graph, a loop factor that is none, a window larger than window.size).
  Pipeline(SlamConfig config, PipelineState state);
  ~Pipeline();                         ///< waits for a background search and solve
  Pipeline(const Pipeline&) = delete;  // its parts refer to each other
  Pipeline& operator=(const Pipeline&) = delete;

  /// Processes one scan. `odometry` is the odometry pose at the scan timestamp (any fixed
  /// frame), used when motion.use_odometry is on.
  ScanResult add_scan(const Scan& scan, const std::optional<SE2>& odometry = std::nullopt);
  /// A gyro sample (s, rad/s), used when motion.use_imu is on; samples must come in time order.
  void add_imu(double time, double yaw_rate);
  /// Continues a saved session with a new run in the same map: the next scan starts a new
  /// trajectory at `start` (T_map_scan, where localization in the map placed it), linked to the
  /// nearest kept keyframe by a loop factor, with an empty window and a fresh motion model; its
  /// timestamps need only follow each other, not the earlier run's. Every kept keyframe may
  /// close a loop with the new ones. From here on trajectory(), online_trajectory() and
  /// stats() are the new session's; the graph, the kept keyframes and the map hold both.
  /// Throws std::invalid_argument when nothing is kept to continue from.
  void begin_session(const SE2& start);
  /// The graph pose the current session's trajectory starts at (0 for a first run).
  std::size_t session_start() const { return motion_.session_start(); }
  /// Re-solves the whole graph: the kept keyframes with every loop closure (robustly), then the
  /// scans between them against those; call at the end, or when the full trajectory is wanted.
  /// Waits for a background loop search and solve first. Returns the second solve's report (the
  /// first is stats().last_global).
  SolveReport optimize_all();

  const SlamConfig& config() const { return config_; }
  const PoseGraph& graph() const { return graph_; }
  /// Current estimates of every accepted scan's pose (of this session).
  Trajectory trajectory() const;
  /// Each accepted scan's pose as it was right after that scan (of this session).
  const Trajectory& online_trajectory() const { return online_; }
  const PipelineStats& stats() const { return stats_; }
  /// Keyframes kept beyond the window (by loop.keyframe_distance and angle).
  const std::vector<StoredKeyframe>& kept_keyframes() const { return loops_.keyframes(); }
  const LoopStats& loop_stats() const { return loops_.stats(); }
  /// Every kept keyframe's scan with its current pose estimate, for MapBuilder / build_grid.
  std::vector<MapKeyframe> map_keyframes() const;
  /// The state to go on from. A background solve not yet taken in (running, or within
  /// global.background_lag) is not in it: it is asked for again when the state is restored
  /// (global_solve_due). Nor are the closures of a background loop search not yet taken in
  /// (the next search, loop.attempt_distance on, looks again).
  PipelineState state() const;

 private:
  /// Whether the scan's timestamp cannot be used (not finite, not after the last); if so the
  /// scan is counted as rejected in `out`.
  bool rejected_timestamp(const Scan& scan, ScanResult* out);
  /// Whether too few points survived preprocessing; if so, counted as rejected.
  bool rejected_points(const PreparedScan& prepared, const Scan& scan, ScanResult* out);
  /// Counts a scan that is not used; always true.
  bool reject(ScanRejection why, const std::string& detail, ScanResult* out);
  /// Completes and counts a used scan's result.
  ScanResult accept(ScanResult out);
  /// Adds the scan's pose, its skip factors and the odometry or motion-model factor.
  std::size_t add_pose_and_factors(const FrontEndResult& registered,
                                   const std::optional<SE2>& odometry, ScanResult* out);
  /// Whether `pose` is the first of a continued session (not of the first run).
  bool starts_continued_session(std::size_t pose) const {
    return pose > 0 && pose == session_start();
  }
  /// The first pose of a continued session, tied to the kept keyframe nearest it.
  void link_session_start(std::size_t pose);
  /// The newest pose of the current session, if it has one.
  std::optional<std::size_t> last_session_pose() const;
  void solve_window(std::size_t pose);
  /// Makes the scan a keyframe when it is due, or when no registration placed it; drops its
  /// factors (from `first_factor` on) when it stands still.
  void update_window(std::size_t pose, std::size_t first_factor,
                     std::shared_ptr<const PreparedScan> scan, const Scan& raw, ScanResult* out);
  /// Keeps the keyframe beyond the window when it is due, and searches for its loop closures
  /// when a search is due: on a thread of its own (global.background), or at once.
  void keep_and_close_loops(std::size_t pose, std::shared_ptr<const PreparedScan> scan,
                            const Scan& raw, ScanResult* out);
  /// How the scan being added takes in a background search or solve started by the scan taken
  /// at `started` (global.background_lag): not yet, waiting for it, or only if it has ended.
  enum class Due { not_yet, wait, if_done };
  Due due(double started) const;
  /// Adds what a finished background loop search accepted (noted in `out`, when given); with
  /// `wait`, waits for one still running.
  void collect_loop_search(bool wait, ScanResult* out);
  /// Adds loop closures to the graph, and solves the whole graph when one disagrees with the
  /// estimate.
  void add_loop_closures(const std::vector<LoopClosure>& closures, ScanResult* out);
  /// A solve of the kept keyframes with every loop closure: started on its own thread (or
  /// queued behind the one running), or run at once when global.background is off. Returns
  /// whether the poses moved now.
  bool request_global_solve();
  /// Copies the kept keyframes' problem out of the graph.
  void copy_global_problem();
  /// Carries a finished solve into the graph; with `wait`, waits for one that runs. Starts the
  /// queued one. Returns whether the poses moved.
  bool collect_global_solve(bool wait);
  std::vector<std::size_t> kept_poses() const;
  /// Conditional covariance of a pose (zero when some direction is unconstrained).
  Eigen::Matrix3d pose_covariance(std::size_t pose) const;
  /// The scan with its beams spread over the median scan period when it needs a sweep time
  /// (Scan::needs_sweep_time) and one is known, the period noted in `out`; otherwise nothing.
  std::optional<Scan> with_inferred_sweep(const Scan& scan, ScanResult* out) const;

  SlamConfig config_;
  Parallel parallel_;
  // The background loop searches' own threads: in the scan's, a thread waiting for its
  // registrations could take up a search's task (milliseconds) and hold the scan that long.
  Parallel loop_parallel_;
  DenseSolver window_solver_;
  PoseGraph graph_;
  SlidingWindow window_;
  MotionModel motion_;
  FactorPolicy policy_;
  FrontEnd front_end_;
  LoopCloser loops_;
  GlobalOptimizer global_;
  Trajectory online_;
  PipelineStats stats_;
  std::size_t judged_factors_ = 0;  // factors before this id took part in a global solve
  std::vector<std::size_t> loop_factors_;
  struct GlobalSolve {
    std::size_t judged_before = 0;  // judged_factors_ before the copy
    KeptProblem problem;
    GlobalReport report;
    double seconds = 0.0;
  };
  /// Solves a copied problem, timed (on the solve's thread, or the scan's when synchronous).
  void solve_global_problem(GlobalSolve* job) const;
  // Owned by the solve's thread from copy to collection; the scan's thread then takes it back.
  std::unique_ptr<GlobalSolve> global_solve_;
  std::future<void> global_done_;
  bool global_queued_ = false;  // closures arrived while a solve ran
  // The time of the scan being added, and of those that started the background solve and
  // search (before any scan: due at the first).
  double scan_time_ = -std::numeric_limits<double>::infinity();
  double global_started_ = scan_time_;
  double loop_search_started_ = scan_time_;
  // A loop search verified on its own thread: read by it alone until collected.
  std::unique_ptr<const LoopSearch> loop_search_;
  std::future<std::vector<LoopVerdict>> loop_verdicts_;
};

}  // namespace a1slam

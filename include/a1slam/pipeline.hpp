// pipeline.hpp — the SLAM system as one object: scans (and optional odometry and gyro) in,
// poses out. Each scan is preprocessed once, registered against every keyframe of the
// sliding window in parallel, added to the pose graph as skip factors and the window solved,
// so its pose is known right away; optimize_all() re-solves the whole graph. The CLI, the
// ROS node and the tests all drive this same object.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "a1slam/config.hpp"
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

struct ScanResult {
  bool accepted = false;   ///< false: the scan was not used, see `rejection`
  std::string rejection;   ///< why (bad timestamp, too few points)
  std::size_t pose = 0;    ///< pose id in the graph
  double timestamp = 0.0;  ///< s, start of the sweep
  SE2 T_world_scan;        ///< estimate right after this scan (the online pose)
  /// Covariance of that pose over (x, y, θ), world frame, with the window held fixed (a lower
  /// bound); zero if the pose is not constrained in every direction.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::shared_ptr<const PreparedScan> scan;  ///< the prepared (deskewed) scan, sensor frame
  bool keyframe = false;
  std::size_t registrations = 0;  ///< against window keyframes
  std::size_t factors = 0;        ///< skip factors added
  bool recovered = false;  ///< the anchor registration needed the yaw recovery search
  bool redeskewed = false;  ///< deskewed again with the motion the anchor registration measured
  bool motion_only = false;  ///< no registration succeeded: held by the motion model alone
  bool turn_hypothesis = false;  ///< registered under a turn-rate hypothesis (most of the window failed otherwise)
  ScanTimings timings;
};

struct PipelineStats {
  std::size_t scans = 0;     ///< given to add_scan
  std::size_t accepted = 0;  ///< used
  std::size_t keyframes = 0;
  std::size_t registrations = 0;
  std::size_t iterations = 0;   ///< GICP iterations of the window registrations counted above
  std::size_t skip_factors = 0;
  std::size_t degenerate = 0;   ///< registrations dropped as degenerate
  std::size_t poor_fit = 0;     ///< dropped for fitness above factors.max_fitness
  std::map<std::string, std::size_t> failed;    ///< registrations by failure status
  std::map<std::string, std::size_t> rejected;  ///< scans by reason
  std::size_t recoveries = 0;
  std::size_t redeskews = 0;
  std::size_t motion_only = 0;
  std::size_t turn_hypotheses = 0;  ///< scans registered under a turn-rate hypothesis
  std::size_t window_iterations = 0;  ///< Gauss-Newton iterations of the window solves
  std::vector<ScanTimings> timings;  ///< per accepted scan
};

/// A keyframe's scan for maps: deskewed points and no-return directions, sensor frame.
struct KeyframeScan {
  std::size_t pose = 0;
  std::shared_ptr<const MapScan> scan;
};

class Pipeline {
 public:
  /// Validates the config (std::invalid_argument naming the field).
  explicit Pipeline(SlamConfig config);

  /// Processes one scan. `odometry` is the odometry pose at the scan timestamp (any fixed
  /// frame), used when motion.use_odometry is on.
  ScanResult add_scan(const Scan& scan, const std::optional<SE2>& odometry = std::nullopt);
  /// A gyro sample (s, rad/s), used when motion.use_imu is on; samples must come in time order.
  void add_imu(double time, double yaw_rate);
  /// Re-solves the whole graph (sparse); call at the end, or when the full trajectory is wanted.
  SolveReport optimize_all();

  const SlamConfig& config() const { return config_; }
  const PoseGraph& graph() const { return graph_; }
  /// Current estimates of every accepted scan's pose.
  Trajectory trajectory() const;
  /// Each accepted scan's pose as it was right after that scan.
  const Trajectory& online_trajectory() const { return online_; }
  const PipelineStats& stats() const { return stats_; }
  const std::vector<KeyframeScan>& keyframe_scans() const { return keyframe_scans_; }
  /// Every keyframe's scan with its current pose estimate, for MapBuilder / build_grid.
  std::vector<MapKeyframe> map_keyframes() const;

 private:
  struct Prediction {
    SE2 pose;               // T_world_scan predicted at the new timestamp
    Eigen::Vector3d twist;  // body-frame velocity for deskewing (m/s, rad/s)
  };
  SweepMotion sweep_motion(const Eigen::Vector3d& twist, const Scan& scan) const;
  std::optional<std::string> check_timestamp(const Scan& scan) const;
  Prediction predict(double timestamp, const std::optional<SE2>& odometry) const;
  /// Registers against every window keyframe from `predicted`; after a successful anchor
  /// without the coarse stage (the guesses are already in the basin).
  std::vector<RegistrationResult> register_window(const PreparedScan& scan, const SE2& predicted, bool anchored) const;
  /// Registers against the newest keyframe (fine stage only, then coarse to fine, then with a
  /// yaw search, until one succeeds) and moves the
  /// prediction to the result; deskews again if the measured motion differs. False when no
  /// registration succeeded (then the window is registered from the plain prediction).
  bool anchor(const Scan& raw, Prediction* prediction, std::shared_ptr<const PreparedScan>* scan, ScanResult* out) const;
  /// Anchor, then the window; from the plain prediction again if the window disagrees.
  std::vector<RegistrationResult> register_scan(const Scan& raw, Prediction* prediction,
                                                std::shared_ptr<const PreparedScan>* scan, ScanResult* out);
  /// Registrations that make skip factors.
  std::size_t usable(const std::vector<RegistrationResult>& results) const;
  /// Whether at least half of the registrations make skip factors.
  bool most_usable(const std::vector<RegistrationResult>& results) const;
  /// When most of the window failed: re-registers under turn-rate hypotheses (motion.turn_rate_*)
  /// and keeps the one with the most usable registrations, if better than `results`.
  void try_turn_rates(const Scan& raw, const Prediction& predicted, Prediction* prediction,
                      std::shared_ptr<const PreparedScan>* scan, std::vector<RegistrationResult>* results, ScanResult* out);
  /// Conditional covariance of a pose (zero when some direction is unconstrained).
  Eigen::Matrix3d pose_covariance(std::size_t pose) const;
  /// Why a registration makes no skip factor, if it does not.
  enum class Rejection { failed, degenerate, poor_fit };
  std::optional<Rejection> rejection(const RegistrationResult& r) const;
  std::size_t add_pose_and_factors(const Prediction& prediction, const std::vector<RegistrationResult>& results,
                                   const std::optional<SE2>& odometry, ScanResult* out);
  void solve_window(std::size_t pose);
  void update_window(std::size_t pose, std::shared_ptr<const PreparedScan> scan, const Scan& raw, ScanResult* out);
  double integrate_yaw(double from, double to) const;

  SlamConfig config_;
  Parallel parallel_;
  DenseSolver window_solver_;
  SparseSolver batch_solver_;
  PoseGraph graph_;
  SlidingWindow window_;
  Trajectory online_;
  PipelineStats stats_;
  std::vector<KeyframeScan> keyframe_scans_;
  std::deque<std::pair<double, double>> imu_;  // (time, yaw rate), oldest first
  std::optional<SE2> last_odometry_;
};

}  // namespace a1slam

// motion_model.hpp — where the robot will be at the next scan and how it moves during the
// sweep: constant velocity from recent estimates, or the odometry increment, with the gyro's
// yaw when there is one. Holds the gyro buffer and the last odometry pose; reads poses from
// the graph and never changes it.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "a1slam/gicp.hpp"
#include "a1slam/pose_graph.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/scan.hpp"

namespace a1slam {

/// The first pose and how firmly it is held.
struct PriorSettings {
  double x = 0.0;                 ///< m
  double y = 0.0;                 ///< m
  double theta_deg = 0.0;         ///< deg
  double sigma_xy = 1e-3;         ///< m
  double sigma_theta_deg = 0.01;  ///< deg
};

/// Motion prediction between scans and the factors that hold the graph together without it.
struct MotionSettings {
  bool use_odometry = false;              ///< predict from odometry and add odometry factors
  double odometry_sigma_xy = 0.05;        ///< m per m travelled (odometry factors)
  double odometry_sigma_theta_deg = 2.0;  ///< deg per rad turned, plus 0.5 deg
  /// An odometry step faster than these (plus 0.5 m and 30 deg of slack) is a jump (a reset,
  /// an overflow), not motion.
  double odometry_max_speed = 5.0;            ///< m/s
  double odometry_max_turn_rate_deg = 360.0;  ///< deg/s
  /// With odometry, registration looks for the pose only within odometry's error of its
  /// step: ±(odometry_search_xy + odometry_search_share × distance) m and
  /// ±(odometry_search_deg + odometry_search_share × turn) deg around it.
  double odometry_search_xy = 0.3;
  double odometry_search_deg = 10.0;
  double odometry_search_share = 0.5;
  bool use_imu = false;  ///< predict the rotation from gyro yaw rates
  double max_gap = 1.0;  ///< s; after a longer gap between scans, predict no motion ...
  /// ... unless it is also no longer than this many of the recent scan intervals (median of
  /// the last ten): a log thinned to keyframes seconds apart is a steady stream, not a gap
  double max_gap_periods = 3.0;
  double velocity_span = 0.3;  ///< s of past poses the constant-velocity model averages over
  /// The last two steps' velocities may differ by this share of the faster (plus 0.05 m/s) for
  /// the velocity to count as measured (Prediction::measured): one wrong registration then
  /// cannot set the speed a bare corridor is walked at.
  double velocity_agreement = 0.25;
  double redeskew_threshold = 0.005;  ///< m (and rad): deskew again when the registered motion
                                      ///< moves the sweep's end this much
  /// The window's registrations of a scan also measure the motion during its sweep: how far
  /// the twist it was deskewed with (extrapolated from past poses) is off, to first order.
  /// The scan is deskewed with the twist so corrected (when that moves its sweep's end
  /// redeskew_threshold) and its registrations follow. A gait's sway and yaw wobble, and a
  /// turn that stops, are not in the past poses: simulated presets 0.0057-0.0075 ->
  /// 0.0031-0.0044 m APE, the office loop 0.029 -> 0.007 m, the aggressive 5 Hz runs
  /// 0.018-0.034 -> 0.010-0.017 m. Not with a gyro (its yaw over the sweep is measured).
  bool measure_sweep = true;
  /// That correction is damped by this share of its information's mean eigenvalue
  /// (Levenberg-Marquardt), so what the registrations barely measure (a corridor's axis, a
  /// noisy scan) stays near the extrapolated twist: against none, the hard profile's a1_4 9.8
  /// -> 10.6 mm APE, the office 5.5 -> 6.6 mm, a1_2 2.6 -> 3.6 mm.
  double sweep_damping = 0.1;
  /// m/s and rad/s: the most that correction changes the velocity and the turn rate. One
  /// beyond them may be a wrong minimum the window agreed on (a turn burst the prediction
  /// missed bends the sweep): the turn-rate hypotheses are tried first, then it is capped.
  /// Uncapped, or with no hypotheses, one aggressive 5 Hz run lost track.
  double sweep_max_speed_change = 0.5;
  double sweep_max_turn_change = 1.0;
  double recovery_yaw_step_deg =
      12.0;  ///< yaw offsets tried when registration against the newest keyframe fails
  int recovery_yaw_steps = 3;  ///< offsets tried on each side (0: no recovery search)
  double turn_rate_step =
      1.0;  ///< rad/s; turn-rate hypotheses tried when most of the window fails to register
  int turn_rate_steps = 3;         ///< hypotheses on each side (0: none)
  double fallback_sigma_xy = 0.2;  ///< m, motion-model factor when no registration succeeded
  double fallback_sigma_theta_deg = 15.0;  ///< deg, of that factor
};

/// The predicted pose of a new scan and the body velocity for deskewing it.
struct Prediction {
  SE2 pose;                                         ///< T_world_scan at the scan's timestamp
  Eigen::Vector3d twist = Eigen::Vector3d::Zero();  ///< body frame (m/s, m/s, rad/s)
  /// The step from the last pose measured by odometry, when it was (its error is bounded).
  std::optional<SE2> odometry_step;
  /// The motion extrapolated was measured: odometry's step, or the velocity of a last scan
  /// that measured it (MotionModel::set_last_scan) whose step agrees with the one before
  /// (velocity_agreement), with no gap since. Not a guess that follows a stop, a gap, one
  /// wrong registration or a stretch the scans could not tell.
  bool measured = false;
};

/// What a motion model remembers between scans (besides the graph), to be saved and restored.
struct MotionState {
  std::deque<std::pair<double, double>> imu;  ///< (time s, yaw rate rad/s), oldest first
  std::optional<SE2> last_odometry;
  bool last_registered = true;
  bool velocity_measured = false;  ///< see MotionModel::set_last_scan
  /// The graph pose at which the current session's trajectory starts (0: the first run's) ...
  std::size_t session_start = 0;
  /// ... and that first pose's place in the map, when a session was continued (otherwise the
  /// prior's).
  std::optional<SE2> session_pose;
};

class MotionModel {
 public:
  MotionModel(const MotionSettings& motion, const PriorSettings& prior);

  /// The prediction at `timestamp` after the graph's last pose (the prior's pose for the
  /// first scan, the session's start for the first of a continued session). `odometry`: the
  /// odometry pose at that time, when odometry is used.
  Prediction predict(const PoseGraph& graph, double timestamp,
                     const std::optional<SE2>& odometry) const;
  /// How the sensor moved during `scan`'s sweep: the constant `twist`, with the gyro's yaw
  /// when there is a gyro.
  SweepMotion sweep_motion(const Eigen::Vector3d& twist, const Scan& scan) const;
  /// How far off the twist `scan` was deskewed with is, as its registrations `measured`
  /// agree (sweep_twist_correction, damped by sweep_damping); nullopt when they cannot tell,
  /// or they do not measure it (measure_sweep off, no beam times, a gyro's yaw over it).
  std::optional<Eigen::Vector3d> sweep_correction(
      const PreparedScan& scan, const std::vector<const RegistrationResult*>& measured) const;
  /// Whether a correction of that twist is within sweep_max_speed_change and
  /// sweep_max_turn_change.
  bool within_sweep_bounds(const Eigen::Vector3d& correction) const;
  /// The twist `scan`'s sweep made: the one it was deskewed with moved by `correction`, capped
  /// at sweep_max_*; nullopt when that bends the sweep by less than redeskew_threshold.
  std::optional<Eigen::Vector3d> measured_sweep_twist(const PreparedScan& scan,
                                                      Eigen::Vector3d correction) const;
  /// Whether a sweep of `sweep` s deskewed at `deskewed` ends at least redeskew_threshold from
  /// where it ends at `moved` (body twists).
  bool bends_sweep(const Eigen::Vector3d& deskewed, const Eigen::Vector3d& moved,
                   double sweep) const;
  /// A gyro sample (s, rad/s); false, and the sample ignored, when it is not finite, not after
  /// the last one, or beyond kMaxYawRate. Samples older than `keep_after` (s, the last pose's
  /// time) that no prediction needs are dropped.
  bool add_imu(double time, double yaw_rate, double keep_after);
  /// rad/s: 2000 deg/s, the top of MEMS gyro ranges, is 35.
  static constexpr double kMaxYawRate = 50.0;
  /// Remembers the scan just added: its odometry pose (the start of the next increment),
  /// whether registration placed it, and whether it measured the velocity (registered well,
  /// or followed a measured velocity where its scans could not tell). A pose the motion model
  /// alone placed says nothing about the velocity: extrapolating it again runs away (metres
  /// per scan on a thinned log).
  void set_last_scan(const std::optional<SE2>& odometry, bool registered, bool measured);
  /// Whether the step from the last odometry reading to `odometry`, over `dt` seconds, is
  /// one no robot makes (odometry_max_speed, odometry_max_turn_rate_deg).
  bool odometry_jumped(const SE2& odometry, double dt) const;
  /// Measures odometry on from this reading, as after a reset.
  void restart_odometry(const SE2& odometry) { last_odometry_ = odometry; }
  const std::optional<SE2>& last_odometry() const { return last_odometry_; }
  /// Starts a new trajectory in the same map at graph pose `first_pose`, placed at `start`:
  /// nothing of the poses before it (their velocity, their times), the gyro samples or the
  /// odometry carries over.
  void begin_session(const SE2& start, std::size_t first_pose);
  /// The graph pose the current session's trajectory starts at.
  std::size_t session_start() const { return session_start_; }
  /// The median interval between the session's last eleven poses (s); nothing before two.
  std::optional<double> scan_period(const PoseGraph& graph) const;
  /// Whether turns are measured (gyro samples, or odometry) rather than guessed.
  bool measures_turns() const;
  MotionState state() const;
  void restore(MotionState state);

 private:
  double integrate_yaw(double from, double to) const;
  /// Whether the last two steps of the graph moved at about the same velocity
  /// (velocity_agreement).
  bool steady(const PoseGraph& graph) const;
  /// The longest interval after the graph's last pose that still continues its motion (s),
  /// given the graph's scan_period().
  double gap_limit(const std::optional<double>& period) const;

  MotionSettings settings_;
  SE2 first_pose_;
  std::deque<std::pair<double, double>> imu_;  // (time, yaw rate), oldest first
  std::optional<SE2> last_odometry_;
  bool last_registered_ = true;
  bool velocity_measured_ = false;
  std::size_t session_start_ = 0;
  std::optional<SE2> session_pose_;
};

}  // namespace a1slam

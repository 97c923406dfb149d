#include "a1slam/motion_model.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace a1slam {

MotionModel::MotionModel(const MotionSettings& motion, const PriorSettings& prior)
    : settings_(motion), first_pose_(prior.x, prior.y, prior.theta_deg * kRadPerDeg) {}

Prediction MotionModel::predict(const PoseGraph& graph, double timestamp,
                                const std::optional<SE2>& odometry) const {
  const std::size_t n = graph.size();
  if (n == session_start_)
    return {session_pose_.value_or(first_pose_), Eigen::Vector3d::Zero(), std::nullopt, false};
  const SE2& last = graph.pose(n - 1);
  const double dt = timestamp - graph.time(n - 1);
  const std::optional<double> period = scan_period(graph);
  const double gap = gap_limit(period);
  // Constant velocity, averaged over the last velocity_span seconds of estimates. Taken from
  // the last two poses alone it feeds back: a pose error skews the velocity, the deskewed
  // next scan registers with the opposite error, and the estimates oscillate scan to scan.
  // The span also covers at least half the usual scan interval: two scans a hundredth of a
  // second apart in a log of scans seconds apart (intel: 30° "in" 0.01 s) are no velocity.
  Eigen::Vector3d twist = Eigen::Vector3d::Zero();
  bool extrapolated = false;
  if (n >= session_start_ + 2) {
    const double shortest = 0.5 * period.value_or(0.0);
    std::size_t first = n - 2;
    while (first > session_start_ &&
           (graph.time(n - 1) - graph.time(first - 1) <= settings_.velocity_span ||
            graph.time(n - 1) - graph.time(first) < shortest))
      --first;
    const double span = graph.time(n - 1) - graph.time(first);
    if (span > 0.0 && graph.time(n - 1) - graph.time(n - 2) <= gap) {
      twist = graph.pose(first).between(last).log() / span;
      extrapolated = true;
    }
  }
  if (dt > gap || !last_registered_) {
    twist.setZero();
    extrapolated = false;
  }
  // Across more than max_gap (a stream of keyframes seconds apart) the translation goes on
  // but the turn rate is not extrapolated: turns come in bursts, and a turn measured over one
  // second extrapolated over five is a spin.
  if (dt > settings_.max_gap) twist.z() = 0.0;
  SE2 motion = SE2::exp(twist * dt);
  if (odometry && last_odometry_) motion = last_odometry_->between(*odometry);
  if (settings_.use_imu && !imu_.empty()) {
    motion = SE2(motion.x(), motion.y(), integrate_yaw(graph.time(n - 1), timestamp));
  }
  const std::optional<SE2> measured =
      odometry && last_odometry_ ? std::optional<SE2>(motion) : std::nullopt;
  if (dt > 0.0) twist = motion.log() / dt;
  return {last * motion, twist, measured,
          measured || (extrapolated && velocity_measured_ && steady(graph))};
}

bool MotionModel::steady(const PoseGraph& graph) const {
  const std::size_t n = graph.size();
  if (n < session_start_ + 3) return false;
  const auto velocity = [&graph](std::size_t to) {
    const double dt = graph.time(to) - graph.time(to - 1);
    return Eigen::Vector2d((graph.pose(to).translation() - graph.pose(to - 1).translation()) / dt);
  };
  const Eigen::Vector2d now = velocity(n - 1), before = velocity(n - 2);
  constexpr double kSlack = 0.05;  // m/s: standing still, or nearly, is steady too
  return (now - before).norm() <=
         settings_.velocity_agreement * std::max(now.norm(), before.norm()) + kSlack;
}

bool MotionModel::odometry_jumped(const SE2& odometry, double dt) const {
  if (!last_odometry_) return false;
  const SE2 step = last_odometry_->between(odometry);
  const double span = std::max(dt, 0.0);
  return !step.is_finite() ||
         step.translation().norm() > settings_.odometry_max_speed * span + 0.5 ||
         std::abs(step.theta()) > (settings_.odometry_max_turn_rate_deg * span + 30.0) * kRadPerDeg;
}

std::optional<double> MotionModel::scan_period(const PoseGraph& graph) const {
  const std::size_t n = graph.size();
  const std::size_t count =
      std::min<std::size_t>(n > session_start_ ? n - session_start_ - 1 : 0, 10);
  if (count == 0) return std::nullopt;
  std::vector<double> intervals;
  for (std::size_t i = n - count; i < n; ++i)
    intervals.push_back(graph.time(i) - graph.time(i - 1));
  const auto mid = intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2);
  std::nth_element(intervals.begin(), mid, intervals.end());
  return *mid;
}

double MotionModel::gap_limit(const std::optional<double>& period) const {
  return period ? std::max(settings_.max_gap, settings_.max_gap_periods * *period)
                : settings_.max_gap;
}

SweepMotion MotionModel::sweep_motion(const Eigen::Vector3d& twist, const Scan& scan) const {
  SweepMotion motion{twist, {}};
  if (!settings_.use_imu || imu_.empty()) return motion;
  // The gyro's yaw over the sweep, sampled at the beams' spacing in time (20 samples suffice).
  const double duration = scan.sweep_duration();
  if (!(duration > 0.0)) return motion;
  for (int i = 0; i <= 20; ++i) {
    const double tau = duration * i / 20.0;
    motion.yaw.emplace_back(tau, integrate_yaw(scan.timestamp, scan.timestamp + tau));
  }
  return motion;
}

std::optional<Eigen::Vector3d> MotionModel::sweep_correction(
    const PreparedScan& scan, const std::vector<const RegistrationResult*>& measured) const {
  if (!settings_.measure_sweep || !scan.sweep.yaw.empty() || scan.times.empty())
    return std::nullopt;
  return sweep_twist_correction(measured, settings_.sweep_damping);
}

bool MotionModel::within_sweep_bounds(const Eigen::Vector3d& correction) const {
  return correction.head<2>().norm() <= settings_.sweep_max_speed_change &&
         std::abs(correction.z()) <= settings_.sweep_max_turn_change;
}

std::optional<Eigen::Vector3d> MotionModel::measured_sweep_twist(const PreparedScan& scan,
                                                                 Eigen::Vector3d correction) const {
  if (scan.times.empty()) return std::nullopt;
  const double speed = correction.head<2>().norm();
  if (speed > settings_.sweep_max_speed_change)
    correction.head<2>() *= settings_.sweep_max_speed_change / speed;
  correction.z() =
      std::clamp(correction.z(), -settings_.sweep_max_turn_change, settings_.sweep_max_turn_change);
  const Eigen::Vector3d twist = scan.sweep.twist + correction;
  const double sweep = *std::max_element(scan.times.begin(), scan.times.end());
  if (!bends_sweep(scan.sweep.twist, twist, sweep)) return std::nullopt;
  return twist;
}

bool MotionModel::bends_sweep(const Eigen::Vector3d& deskewed, const Eigen::Vector3d& moved,
                              double sweep) const {
  const SE2 drift = SE2::exp(deskewed * sweep).between(SE2::exp(moved * sweep));
  const double threshold = settings_.redeskew_threshold;
  return drift.translation().norm() >= threshold || std::abs(drift.theta()) >= threshold;
}

double MotionModel::integrate_yaw(double from, double to) const {
  // Trapezoids between samples, the end samples held at the interval's edges.
  double yaw = 0.0;
  for (std::size_t i = 0; i + 1 < imu_.size(); ++i) {
    const double a = std::max(from, imu_[i].first), b = std::min(to, imu_[i + 1].first);
    if (b <= a) continue;
    yaw += 0.5 * (imu_[i].second + imu_[i + 1].second) * (b - a);
  }
  if (!imu_.empty() && to > imu_.back().first) {
    yaw += imu_.back().second * (to - std::max(from, imu_.back().first));
  }
  return yaw;
}

bool MotionModel::add_imu(double time, double yaw_rate, double keep_after) {
  if (!std::isfinite(time) || !(std::abs(yaw_rate) <= kMaxYawRate)) return false;
  if (!imu_.empty() && !(time > imu_.back().first)) return false;
  imu_.emplace_back(time, yaw_rate);
  // Keep only what the next prediction can need.
  while (imu_.size() > 2 && imu_[1].first <= keep_after) imu_.pop_front();
  return true;
}

void MotionModel::set_last_scan(const std::optional<SE2>& odometry, bool registered,
                                bool measured) {
  if (odometry) last_odometry_ = odometry;
  last_registered_ = registered;
  velocity_measured_ = measured;
}

bool MotionModel::measures_turns() const {
  return (settings_.use_imu && !imu_.empty()) || (settings_.use_odometry && last_odometry_);
}

void MotionModel::begin_session(const SE2& start, std::size_t first_pose) {
  imu_.clear();
  last_odometry_.reset();
  last_registered_ = true;
  velocity_measured_ = false;
  session_start_ = first_pose;
  session_pose_ = start;
}

MotionState MotionModel::state() const {
  return {imu_,           last_odometry_, last_registered_, velocity_measured_,
          session_start_, session_pose_};
}

void MotionModel::restore(MotionState state) {
  imu_ = std::move(state.imu);
  last_odometry_ = state.last_odometry;
  last_registered_ = state.last_registered;
  velocity_measured_ = state.velocity_measured;
  session_start_ = state.session_start;
  session_pose_ = state.session_pose;
}

}  // namespace a1slam

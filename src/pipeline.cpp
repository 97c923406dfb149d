#include "a1slam/pipeline.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

namespace a1slam {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

class Stopwatch {
 public:
  double lap_us() {
    const auto now = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(now - last_).count();
    last_ = now;
    return us;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

Pipeline::Pipeline(SlamConfig config)
    : config_((config.validate(), std::move(config))),
      parallel_(config_.threads),
      window_(config_.window) {}

ScanResult Pipeline::add_scan(const Scan& scan, const std::optional<SE2>& odometry) {
  Stopwatch clock;
  ScanResult out;
  out.timestamp = scan.timestamp;
  ++stats_.scans;
  const auto reject = [&](std::string reason) {
    ++stats_.rejected[reason.substr(0, reason.find(':'))];
    out.rejection = std::move(reason);
    return out;
  };
  if (auto bad = check_timestamp(scan)) return reject(*bad);
  const std::optional<SE2> odom = config_.motion.use_odometry ? odometry : std::nullopt;
  Prediction prediction = predict(scan.timestamp, odom);
  auto prepared = std::make_shared<const PreparedScan>(preprocess(scan, config_.preprocess, sweep_motion(prediction.twist, scan)));
  out.timings.preprocess = clock.lap_us();
  if (prepared->size() < config_.gicp.min_points) {
    return reject("too few points: " + std::to_string(prepared->size()) + " usable of " + std::to_string(scan.size()));
  }
  const std::vector<RegistrationResult> results = register_scan(scan, &prediction, &prepared, &out);
  out.timings.registration = clock.lap_us();
  out.pose = add_pose_and_factors(prediction, results, odom, &out);
  solve_window(out.pose);
  out.timings.solve = clock.lap_us();
  update_window(out.pose, prepared, scan, &out);
  out.accepted = true;
  out.T_world_scan = graph_.pose(out.pose);
  out.covariance = pose_covariance(out.pose);
  out.scan = prepared;
  online_.push_back(scan.timestamp, out.T_world_scan);
  ++stats_.accepted;
  out.timings.total = out.timings.preprocess + out.timings.registration + out.timings.solve + clock.lap_us();
  stats_.timings.push_back(out.timings);
  return out;
}

std::vector<RegistrationResult> Pipeline::register_scan(const Scan& raw, Prediction* prediction,
                                                        std::shared_ptr<const PreparedScan>* scan, ScanResult* out) {
  const Prediction predicted = *prediction;
  const auto deskewed_as_predicted = *scan;
  const bool anchored = anchor(raw, prediction, scan, out);
  std::vector<RegistrationResult> results = register_window(**scan, prediction->pose, anchored);
  if (anchored && !most_usable(results)) {
    // Most of the window disagrees with the anchor: it found a wrong minimum. Register the
    // window from the plain prediction instead, with the coarse stage.
    *prediction = predicted;
    *scan = deskewed_as_predicted;
    out->recovered = out->redeskewed = false;
    results = register_window(**scan, prediction->pose, false);
  }
  if (!most_usable(results)) try_turn_rates(raw, predicted, prediction, scan, &results, out);
  stats_.recoveries += out->recovered ? 1 : 0;
  stats_.redeskews += out->redeskewed ? 1 : 0;
  stats_.turn_hypotheses += out->turn_hypothesis ? 1 : 0;
  return results;
}

std::size_t Pipeline::usable(const std::vector<RegistrationResult>& results) const {
  return static_cast<std::size_t>(
      std::count_if(results.begin(), results.end(), [this](const RegistrationResult& r) { return !rejection(r); }));
}

bool Pipeline::most_usable(const std::vector<RegistrationResult>& results) const {
  return 2 * usable(results) >= results.size();
}

void Pipeline::try_turn_rates(const Scan& raw, const Prediction& predicted, Prediction* prediction,
                              std::shared_ptr<const PreparedScan>* scan, std::vector<RegistrationResult>* results,
                              ScanResult* out) {
  const MotionSettings& m = config_.motion;
  // With a gyro or odometry the turn is measured, not guessed.
  if (m.turn_rate_steps <= 0 || results->empty() || (m.use_imu && !imu_.empty()) || (m.use_odometry && last_odometry_)) return;
  // A turn burst that began after the last scan bends this sweep and moved its start: both
  // the deskew and the prediction are off. Try the scan as if the robot had been turning
  // faster or slower since the last scan, and keep the hypothesis that the most of the window
  // agrees with (on a tie the one nearest the prediction: breaking ties by fitness instead
  // chose wrong turns on the 5 Hz aggressive presets).
  std::size_t best = usable(*results);
  const double dt = raw.timestamp - graph_.time(graph_.size() - 1);
  for (int k = 1; k <= m.turn_rate_steps; ++k) {
    for (const int sign : {1, -1}) {
      const double offset = sign * k * m.turn_rate_step;
      Prediction trial = predicted;
      trial.twist.z() += offset;
      trial.pose = predicted.pose * SE2(0.0, 0.0, offset * dt);
      auto trial_scan = std::make_shared<const PreparedScan>(preprocess(raw, config_.preprocess, sweep_motion(trial.twist, raw)));
      ScanResult trial_out;
      const bool anchored = anchor(raw, &trial, &trial_scan, &trial_out);
      std::vector<RegistrationResult> trial_results = register_window(*trial_scan, trial.pose, anchored);
      const auto trial_usable = usable(trial_results);
      if (trial_usable <= best) continue;
      best = trial_usable;
      *prediction = trial;
      *scan = std::move(trial_scan);
      *results = std::move(trial_results);
      out->recovered = trial_out.recovered;
      out->redeskewed = trial_out.redeskewed;
      out->turn_hypothesis = true;
    }
  }
}

Eigen::Matrix3d Pipeline::pose_covariance(std::size_t pose) const {
  const Eigen::Matrix3d information = graph_.conditional_information(pose);
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(information);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || information.determinant() <= 1e-12) {
    return Eigen::Matrix3d::Zero();  // not constrained in every direction
  }
  return information.inverse();
}

std::optional<std::string> Pipeline::check_timestamp(const Scan& scan) const {
  if (!std::isfinite(scan.timestamp)) return std::string("bad timestamp: not finite");
  if (graph_.size() > 0 && !(scan.timestamp > graph_.time(graph_.size() - 1))) {
    return "timestamp not increasing: " + std::to_string(scan.timestamp) + " after " +
           std::to_string(graph_.time(graph_.size() - 1));
  }
  return std::nullopt;
}

Pipeline::Prediction Pipeline::predict(double timestamp, const std::optional<SE2>& odometry) const {
  const std::size_t n = graph_.size();
  if (n == 0) {
    return {SE2(config_.prior.x, config_.prior.y, config_.prior.theta_deg * kDeg), Eigen::Vector3d::Zero()};
  }
  const SE2& last = graph_.pose(n - 1);
  const double dt = timestamp - graph_.time(n - 1);
  // Constant velocity, averaged over the last velocity_span seconds of estimates. Taken from
  // the last two poses alone it feeds back: a pose error skews the velocity, the deskewed
  // next scan registers with the opposite error, and the estimates oscillate scan to scan.
  Eigen::Vector3d twist = Eigen::Vector3d::Zero();
  if (n >= 2) {
    std::size_t first = n - 2;
    while (first > 0 && graph_.time(n - 1) - graph_.time(first - 1) <= config_.motion.velocity_span) --first;
    const double span = graph_.time(n - 1) - graph_.time(first);
    if (span > 0.0 && graph_.time(n - 1) - graph_.time(n - 2) <= config_.motion.max_gap) {
      twist = graph_.pose(first).between(last).log() / span;
    }
  }
  if (dt > config_.motion.max_gap) twist.setZero();
  SE2 motion = SE2::exp(twist * dt);
  if (odometry && last_odometry_) motion = last_odometry_->between(*odometry);
  if (config_.motion.use_imu && !imu_.empty()) {
    motion = SE2(motion.x(), motion.y(), integrate_yaw(graph_.time(n - 1), timestamp));
  }
  if (dt > 0.0) twist = motion.log() / dt;
  return {last * motion, twist};
}

SweepMotion Pipeline::sweep_motion(const Eigen::Vector3d& twist, const Scan& scan) const {
  SweepMotion motion{twist, {}};
  if (!config_.motion.use_imu || imu_.empty()) return motion;
  // The gyro's yaw over the sweep, sampled at the beams' spacing in time (20 samples suffice).
  const double duration = scan.sweep_duration();
  if (!(duration > 0.0)) return motion;
  for (int i = 0; i <= 20; ++i) {
    const double tau = duration * i / 20.0;
    motion.yaw.emplace_back(tau, integrate_yaw(scan.timestamp, scan.timestamp + tau));
  }
  return motion;
}

double Pipeline::integrate_yaw(double from, double to) const {
  // Trapezoids between samples, the end samples held at the interval's edges.
  double yaw = 0.0;
  for (std::size_t i = 0; i + 1 < imu_.size(); ++i) {
    const double a = std::max(from, imu_[i].first), b = std::min(to, imu_[i + 1].first);
    if (b <= a) continue;
    yaw += 0.5 * (imu_[i].second + imu_[i + 1].second) * (b - a);
  }
  if (!imu_.empty() && to > imu_.back().first) yaw += imu_.back().second * (to - std::max(from, imu_.back().first));
  return yaw;
}

void Pipeline::add_imu(double time, double yaw_rate) {
  if (!std::isfinite(time) || !std::isfinite(yaw_rate)) return;
  if (!imu_.empty() && !(time > imu_.back().first)) return;
  imu_.emplace_back(time, yaw_rate);
  // Keep only what the next prediction can need.
  const double oldest = graph_.size() > 0 ? graph_.time(graph_.size() - 1) : time;
  while (imu_.size() > 2 && imu_[1].first <= oldest) imu_.pop_front();
}

std::vector<RegistrationResult> Pipeline::register_window(const PreparedScan& scan, const SE2& predicted,
                                                          bool anchored) const {
  std::vector<const PreparedScan*> targets;
  std::vector<SE2> guesses;
  for (const Keyframe& k : window_.keyframes()) {
    targets.push_back(k.scan.get());
    guesses.push_back(graph_.pose(k.pose).between(predicted));
  }
  GicpSettings settings = config_.gicp;
  if (anchored) settings.coarse_correspondence_distance = 0.0;  // the guesses are already in the basin
  return register_many(targets, scan, guesses, settings, parallel_);
}

bool Pipeline::anchor(const Scan& raw, Prediction* prediction, std::shared_ptr<const PreparedScan>* scan,
                      ScanResult* out) const {
  if (window_.empty()) return false;
  const Keyframe& newest = window_.keyframes().back();
  const SE2& keyframe_pose = graph_.pose(newest.pose);
  // The prediction is usually inside the fine stage's basin, and starting the fine stage from
  // it rather than from the coarse stage's optimum is both cheaper and closer (office loop:
  // 0.087 -> 0.040 m APE); the coarse stage is the fallback.
  GicpSettings fine_only = config_.gicp;
  fine_only.coarse_correspondence_distance = 0.0;
  const SE2 guess = keyframe_pose.between(prediction->pose);
  RegistrationResult r = register_scans(*newest.scan, **scan, guess, fine_only, &parallel_);
  if (!r.ok()) r = register_scans(*newest.scan, **scan, guess, config_.gicp, &parallel_);
  if (!r.ok()) {
    // A sudden turn (a teleoperated robot, a slipping leg) leaves the constant-velocity guess
    // outside GICP's basin: try yaw offsets, keep the best that registers.
    std::optional<RegistrationResult> best;
    for (int k = 1; k <= config_.motion.recovery_yaw_steps && !best; ++k) {
      for (const int sign : {1, -1}) {
        const SE2 turned = prediction->pose * SE2(0, 0, sign * k * config_.motion.recovery_yaw_step_deg * kDeg);
        const RegistrationResult candidate = register_scans(*newest.scan, **scan, keyframe_pose.between(turned), config_.gicp, &parallel_);
        if (candidate.ok() && (!best || candidate.inlier_ratio > best->inlier_ratio)) best = candidate;
      }
    }
    if (!best) return false;
    r = *best;
    out->recovered = true;
  }
  const SE2 registered = keyframe_pose * r.T_target_source;
  prediction->pose = registered;
  const std::size_t n = graph_.size();
  const double dt = raw.timestamp - graph_.time(n - 1);
  if (config_.preprocess.deskew && dt > 0.0 && dt <= config_.motion.max_gap) {
    // The sweep was deskewed with the velocity averaged over the past; where the registration
    // says the robot moved otherwise (a turn burst starting), deskew with the motion just
    // measured. The error of this pose then only feeds its own deskew.
    const Eigen::Vector3d twist = graph_.pose(n - 1).between(registered).log() / dt;
    const double sweep = raw.sweep_duration();
    const SE2 drift = SE2::exp(prediction->twist * sweep).between(SE2::exp(twist * sweep));
    const double threshold = config_.motion.redeskew_threshold;
    if (drift.translation().norm() >= threshold || std::abs(drift.theta()) >= threshold) {
      const SweepMotion before = sweep_motion(prediction->twist, raw), after = sweep_motion(twist, raw);
      *scan = std::make_shared<const PreparedScan>(redeskew(**scan, before, after));
      out->redeskewed = true;
      // The registration fitted the sweep as first deskewed; deskewing again moves each point
      // by after(τ)·before(τ)⁻¹, so the pose that fits the new points moves back by about that
      // motion at mid-sweep (the points' mean time). From there, register the new points
      // again: the window's registrations then start within a millimetre or so of their
      // optimum (office loop: 2.7 -> 1.9 GICP iterations each).
      const double mid = 0.5 * sweep;
      prediction->pose = registered * (after.at(mid) * before.at(mid).inverse()).inverse();
      const RegistrationResult again = register_scans(*newest.scan, **scan, keyframe_pose.between(prediction->pose), fine_only, &parallel_);
      if (again.ok()) prediction->pose = keyframe_pose * again.T_target_source;
    }
    prediction->twist = twist;
  }
  return true;
}

std::optional<Pipeline::Rejection> Pipeline::rejection(const RegistrationResult& r) const {
  if (!r.ok()) return Rejection::failed;
  if (r.degeneracy < config_.factors.min_degeneracy) return Rejection::degenerate;
  if (r.fitness > config_.factors.max_fitness) return Rejection::poor_fit;
  return std::nullopt;
}

std::size_t Pipeline::add_pose_and_factors(const Prediction& prediction, const std::vector<RegistrationResult>& results,
                                           const std::optional<SE2>& odometry, ScanResult* out) {
  const std::size_t pose = graph_.add_pose(out->timestamp, prediction.pose, false);
  const FactorSettings& fs = config_.factors;
  if (pose == 0) {
    Factor prior;
    prior.kind = FactorKind::prior;
    prior.measurement = prediction.pose;
    prior.information = information_from_sigmas(config_.prior.sigma_xy, config_.prior.sigma_xy,
                                                 config_.prior.sigma_theta_deg * kDeg);
    graph_.add_factor(prior);
  }
  const Eigen::Matrix3d fixed = information_from_sigmas(fs.sigma_x, fs.sigma_y, fs.sigma_theta_deg * kDeg);
  const auto& keyframes = window_.keyframes();
  for (std::size_t i = 0; i < results.size(); ++i) {
    const RegistrationResult& r = results[i];
    ++out->registrations;
    ++stats_.registrations;
    stats_.iterations += static_cast<std::size_t>(r.iterations);
    if (const auto why = rejection(r)) {
      if (*why == Rejection::failed) ++stats_.failed[to_string(r.status)];
      if (*why == Rejection::degenerate) ++stats_.degenerate;
      if (*why == Rejection::poor_fit) ++stats_.poor_fit;
      continue;
    }
    Factor skip;
    skip.kind = FactorKind::skip;
    skip.from = keyframes[i].pose;
    skip.to = pose;
    skip.measurement = r.T_target_source;
    skip.information = fs.information == "gicp" ? Eigen::Matrix3d(r.information * fs.gicp_scale) : fixed;
    skip.kernel = fs.kernel;
    skip.kernel_width = fs.kernel_width;
    graph_.add_factor(skip);
    ++out->factors;
  }
  stats_.skip_factors += out->factors;
  if (pose > 0 && odometry && last_odometry_) {
    const SE2 step = last_odometry_->between(*odometry);
    const double sigma_xy = config_.motion.odometry_sigma_xy * std::max(step.translation().norm(), 0.01);
    const double sigma_theta = config_.motion.odometry_sigma_theta_deg * kDeg * std::abs(step.theta()) + 0.5 * kDeg;
    graph_.add_factor({FactorKind::odometry, pose - 1, pose, step, information_from_sigmas(sigma_xy, sigma_xy, sigma_theta)});
  }
  if (odometry) last_odometry_ = odometry;
  if (pose > 0 && out->factors == 0) {
    // Nothing registered: hold the pose to the motion model, loosely, so the graph stays
    // connected and the next scan can register again.
    out->motion_only = true;
    ++stats_.motion_only;
    const Eigen::Matrix3d loose = information_from_sigmas(config_.motion.fallback_sigma_xy, config_.motion.fallback_sigma_xy,
                                                          config_.motion.fallback_sigma_theta_deg * kDeg);
    graph_.add_factor({FactorKind::motion, pose - 1, pose, graph_.pose(pose - 1).between(prediction.pose), loose});
  }
  return pose;
}

void Pipeline::solve_window(std::size_t pose) {
  std::vector<std::size_t> free{pose};
  for (const Keyframe& k : window_.keyframes()) free.push_back(k.pose);
  // The first keyframe of a run is held by the prior; later ones stay free in the window.
  const SolveReport report = window_solver_.solve(graph_, free, config_.solver.window_iterations, config_.solver.tolerance);
  stats_.window_iterations += static_cast<std::size_t>(report.iterations);
}

void Pipeline::update_window(std::size_t pose, std::shared_ptr<const PreparedScan> scan, const Scan& raw,
                             ScanResult* out) {
  const SE2 newest = window_.empty() ? SE2() : graph_.pose(window_.keyframes().back().pose);
  if (!window_.wants_keyframe(graph_.pose(pose), newest)) return;
  out->keyframe = true;
  ++stats_.keyframes;
  graph_.set_keyframe(pose, true);
  keyframe_scans_.push_back({pose, std::make_shared<const MapScan>(make_map_scan(raw, scan->points))});
  window_.add({pose, std::move(scan)});
}

SolveReport Pipeline::optimize_all() {
  return batch_solver_.solve(graph_, all_poses(graph_), config_.solver.batch_iterations, config_.solver.tolerance);
}

std::vector<MapKeyframe> Pipeline::map_keyframes() const {
  std::vector<MapKeyframe> out;
  out.reserve(keyframe_scans_.size());
  for (const auto& k : keyframe_scans_) out.push_back({graph_.pose(k.pose), k.scan});
  return out;
}

Trajectory Pipeline::trajectory() const {
  Trajectory t;
  for (std::size_t i = 0; i < graph_.size(); ++i) t.push_back(graph_.time(i), graph_.pose(i));
  return t;
}

}  // namespace a1slam

#include "a1slam/pipeline.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <limits>

namespace a1slam {

namespace {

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

void add(const RegistrationCounts& from, RegistrationCounts* to) {
  to->total += from.total;
  to->factors += from.factors;
  to->degenerate += from.degenerate;
  to->poor_fit += from.poor_fit;
  to->iterations += from.iterations;
  to->fitness_sum += from.fitness_sum;
  for (const auto& [status, n] : from.failed) to->failed[status] += n;
}

}  // namespace

const char* to_string(ScanRejection rejection) {
  switch (rejection) {
    case ScanRejection::bad_timestamp:
      return "bad timestamp";
    case ScanRejection::timestamp_not_increasing:
      return "timestamp not increasing";
    case ScanRejection::too_few_points:
      return "too few points";
    case ScanRejection::none:
      break;
  }
  return "none";
}

void PipelineStats::count(const ScanResult& r) {
  ++scans;
  if (!r.accepted) {
    ++rejected[r.rejection];
    return;
  }
  ++accepted;
  keyframes += r.keyframe ? 1 : 0;
  add(r.registrations, &registrations);
  ++anchors[r.anchor];
  if (r.correlative != CorrelativeOutcome::not_run) ++correlative[r.correlative];
  redeskews += r.redeskewed ? 1 : 0;
  motion_only += r.motion_only ? 1 : 0;
  standing_still += r.standing_still ? 1 : 0;
  turn_hypotheses += r.turn_hypothesis ? 1 : 0;
  held += r.held ? 1 : 0;
  kept_keyframes += r.kept ? 1 : 0;
  if (r.inferred_sweep_time > 0.0) {
    ++inferred_sweeps;
    inferred_sweep_time = r.inferred_sweep_time;
  }
  ScanRecord record;
  record.time = r.timestamp;
  record.timings = r.timings;
  const RegistrationCounts& c = r.registrations;
  record.registrations = static_cast<std::uint32_t>(c.total);
  record.factors = static_cast<std::uint32_t>(c.factors);
  record.iterations = static_cast<std::uint32_t>(c.iterations);
  record.fitness = c.factors > 0 ? c.fitness_sum / static_cast<double>(c.factors) : 0.0;
  record.anchor = r.anchor;
  record.keyframe = r.keyframe;
  record.motion_only = r.motion_only;
  record.turn_hypothesis = r.turn_hypothesis;
  record.loop_closures = static_cast<std::uint32_t>(r.loop_closures);
  records.push_back(record);
}

Pipeline::Pipeline(SlamConfig config)
    : config_((config.validate(), std::move(config))),
      parallel_(config_.threads),
      loop_parallel_(config_.threads),
      window_(config_.window),
      motion_(config_.motion, config_.prior),
      policy_(config_),
      front_end_(config_.preprocess, config_.gicp, config_.motion, config_.frontend,
                 config_.correlative, graph_, window_, motion_, policy_, parallel_),
      loops_(config_.loop, config_.preprocess, config_.gicp, config_.correlative,
             config_.global.loop_kernel_width, parallel_),
      global_(config_.global, config_.solver) {}

Pipeline::Pipeline(SlamConfig config, PipelineState state) : Pipeline(std::move(config)) {
  const std::size_t poses = state.graph.size();
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("pipeline state: " + what);
  };
  if (state.window.size() > static_cast<std::size_t>(config_.window.size))
    fail("the window holds more keyframes than window.size");
  for (std::size_t i = 0; i < state.window.size(); ++i) {
    const Keyframe& k = state.window[i];
    if (k.pose >= poses || !k.scan || (i > 0 && k.pose <= state.window[i - 1].pose))
      fail("the window's keyframes are not graph poses in order");
  }
  std::size_t previous = 0;
  for (std::size_t i = 0; i < state.loops.kept.size(); ++i) {
    const StoredKeyframe& k = state.loops.kept[i];
    if (k.pose >= poses || (i > 0 && k.pose <= previous) || !k.scan)
      fail("the kept keyframes are not graph poses in order");
    previous = k.pose;
  }
  if (!state.loops.kept.empty() && state.loops.kept.front().pose != 0)
    fail("the first pose is not kept");
  for (const std::size_t id : state.loop_factors) {
    if (id >= state.graph.factors().size() || state.graph.factors()[id].kind != FactorKind::loop)
      fail("a loop factor id is not a loop factor");
  }
  if (state.judged_factors > state.graph.factors().size())
    fail("more factors judged than the graph holds");
  if (state.motion.session_start > poses ||
      (state.motion.session_start > 0) != state.motion.session_pose.has_value())
    fail("the session's start is not a graph pose");
  if (state.online.size() != poses - state.motion.session_start)
    fail("the online trajectory and the session's poses differ in length");
  graph_ = std::move(state.graph);
  for (Keyframe& k : state.window) window_.add(std::move(k));
  motion_.restore(std::move(state.motion));
  loops_.restore(std::move(state.loops));
  online_ = std::move(state.online);
  stats_ = std::move(state.stats);
  judged_factors_ = state.judged_factors;
  loop_factors_ = std::move(state.loop_factors);
  if (state.global_solve_due) request_global_solve();
}

PipelineState Pipeline::state() const {
  PipelineState s;
  s.graph = graph_;
  s.window.assign(window_.keyframes().begin(), window_.keyframes().end());
  s.motion = motion_.state();
  s.loops = loops_.state();
  s.online = online_;
  s.stats = stats_;
  s.judged_factors = global_solve_ ? global_solve_->judged_before : judged_factors_;
  s.loop_factors = loop_factors_;
  s.global_solve_due = global_solve_ != nullptr || global_queued_;
  return s;
}

Pipeline::~Pipeline() {
  if (loop_verdicts_.valid()) loop_verdicts_.wait();
  if (global_done_.valid()) global_done_.wait();
}

ScanResult Pipeline::add_scan(const Scan& as_given, const std::optional<SE2>& odometry) {
  Stopwatch clock;
  ScanResult out;
  out.timestamp = as_given.timestamp;
  scan_time_ = as_given.timestamp;
  if (const Due d = due(global_started_); d != Due::not_yet)
    out.corrected = collect_global_solve(d == Due::wait);
  if (rejected_timestamp(as_given, &out)) return out;
  const std::optional<Scan> timed = with_inferred_sweep(as_given, &out);
  const Scan& scan = timed ? *timed : as_given;
  const std::optional<SE2> given = config_.motion.use_odometry ? odometry : std::nullopt;
  // A step no robot makes is not motion: predicted and linked without it, measured on from it.
  const bool jumped =
      given && graph_.size() > 0 &&
      motion_.odometry_jumped(*given, scan.timestamp - graph_.time(graph_.size() - 1));
  const std::optional<SE2> odom = jumped ? std::nullopt : given;
  const Prediction predicted = motion_.predict(graph_, scan.timestamp, odom);
  auto prepared = front_end_.prepare(scan, predicted);
  out.timings.preprocess = clock.lap_us();
  if (rejected_points(*prepared, scan, &out)) return out;
  const FrontEndResult registered = front_end_.register_scan(scan, std::move(prepared), predicted);
  out.timings.registration = clock.lap_us();
  if (const Due d = due(loop_search_started_); d != Due::not_yet)
    collect_loop_search(d == Due::wait, &out);
  const std::size_t first_factor = graph_.factors().size();
  out.pose = add_pose_and_factors(registered, odom, &out);
  if (jumped) {
    motion_.restart_odometry(*given);
    ++stats_.odometry_jumps;
  }
  solve_window(out.pose);
  out.timings.solve = clock.lap_us();
  update_window(out.pose, first_factor, registered.scan, scan, &out);
  out.timings.total =
      out.timings.preprocess + out.timings.registration + out.timings.solve + clock.lap_us();
  return accept(std::move(out));
}

ScanResult Pipeline::accept(ScanResult out) {
  out.accepted = true;
  out.T_world_scan = graph_.pose(out.pose);
  out.covariance = pose_covariance(out.pose);
  online_.push_back(out.timestamp, out.T_world_scan);
  stats_.count(out);
  return out;
}

bool Pipeline::rejected_timestamp(const Scan& scan, ScanResult* out) {
  if (!std::isfinite(scan.timestamp))
    return reject(ScanRejection::bad_timestamp, "not finite", out);
  const std::optional<std::size_t> last = last_session_pose();
  if (last && !(scan.timestamp > graph_.time(*last))) {
    return reject(ScanRejection::timestamp_not_increasing,
                  std::to_string(scan.timestamp) + " after " + std::to_string(graph_.time(*last)),
                  out);
  }
  return false;
}

std::optional<std::size_t> Pipeline::last_session_pose() const {
  if (graph_.size() <= session_start()) return std::nullopt;
  return graph_.size() - 1;
}

bool Pipeline::rejected_points(const PreparedScan& prepared, const Scan& scan, ScanResult* out) {
  if (prepared.size() >= config_.gicp.min_points) return false;
  return reject(ScanRejection::too_few_points,
                std::to_string(prepared.size()) + " usable of " + std::to_string(scan.size()), out);
}

bool Pipeline::reject(ScanRejection why, const std::string& detail, ScanResult* out) {
  out->rejection = why;
  out->rejection_detail = std::string(to_string(why)) + ": " + detail;
  stats_.count(*out);
  return true;
}

std::optional<Scan> Pipeline::with_inferred_sweep(const Scan& scan, ScanResult* out) const {
  if (!config_.preprocess.infer_sweep_time || !scan.needs_sweep_time()) return std::nullopt;
  std::optional<double> period = motion_.scan_period(graph_);
  // The second scan has no interval behind it but its own: deskewed from the first interval on
  // (the first scan, with none, stays as measured).
  const std::optional<std::size_t> last = last_session_pose();
  if (!period && last) period = scan.timestamp - graph_.time(*last);
  if (!period || !(*period > 0.0)) return std::nullopt;
  out->inferred_sweep_time = *period;
  return scan.with_sweep_time(*period);
}

Eigen::Matrix3d Pipeline::pose_covariance(std::size_t pose) const {
  const Eigen::Matrix3d information = graph_.conditional_information(pose);
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(information);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || information.determinant() <= 1e-12) {
    return Eigen::Matrix3d::Zero();  // not constrained in every direction
  }
  return information.inverse();
}

void Pipeline::add_imu(double time, double yaw_rate) {
  const std::optional<std::size_t> last = last_session_pose();
  if (!motion_.add_imu(time, yaw_rate, last ? graph_.time(*last) : time)) ++stats_.imu_ignored;
}

std::size_t Pipeline::add_pose_and_factors(const FrontEndResult& registered,
                                           const std::optional<SE2>& odometry, ScanResult* out) {
  const std::size_t pose = graph_.add_pose(out->timestamp, registered.prediction.pose, false);
  const bool first = pose == session_start();
  if (pose == 0) graph_.add_factor(policy_.prior(pose, registered.prediction.pose));
  if (starts_continued_session(pose)) link_session_start(pose);
  const auto& keyframes = window_.keyframes();
  RegistrationCounts& counts = out->registrations;
  for (std::size_t i = 0; i < registered.registrations.size(); ++i) {
    const RegistrationResult& r = registered.registrations[i];
    ++counts.total;
    counts.iterations += static_cast<std::size_t>(r.iterations);
    switch (policy_.judge(r)) {
      case RegistrationOutcome::factor:
        graph_.add_factor(odometry ? policy_.skip_beside_odometry(keyframes[i].pose, pose, r)
                                   : policy_.skip(keyframes[i].pose, pose, r));
        ++counts.factors;
        counts.fitness_sum += r.fitness;
        break;
      case RegistrationOutcome::failed:
        ++counts.failed[r.status];
        break;
      case RegistrationOutcome::degenerate:
        // With odometry along the unconstrained direction, the rest still holds (a corridor's
        // walls fix the heading and the side): without it, the rotation drifts as odometry's.
        if (odometry) graph_.add_factor(policy_.skip_beside_odometry(keyframes[i].pose, pose, r));
        ++counts.degenerate;
        break;
      case RegistrationOutcome::poor_fit:
        ++counts.poor_fit;
        break;
    }
  }
  const std::optional<SE2>& last_odometry = motion_.last_odometry();
  if (!first && odometry && last_odometry) {
    graph_.add_factor(policy_.odometry(pose - 1, pose, last_odometry->between(*odometry)));
  }
  const auto measuring = static_cast<std::size_t>(config_.frontend.velocity_registrations);
  motion_.set_last_scan(odometry, first || counts.factors + counts.degenerate > 0,
                        registered.held || counts.factors >= measuring);
  if (!first && counts.factors == 0) {
    // Nothing registered: hold the pose to the motion model, loosely, so the graph stays
    // connected and the next scan can register again.
    out->motion_only = true;
    graph_.add_factor(
        policy_.motion(pose - 1, pose, graph_.pose(pose - 1).between(registered.prediction.pose)));
  }
  out->scan = registered.scan;
  out->anchor = registered.anchor;
  out->correlative = registered.correlative;
  out->redeskewed = registered.redeskewed;
  out->turn_hypothesis = registered.turn_hypothesis;
  out->held = registered.held;
  return pose;
}

void Pipeline::begin_session(const SE2& start) {
  if (loops_.keyframes().empty())
    throw std::invalid_argument("Pipeline::begin_session: no kept keyframe to continue from");
  collect_loop_search(true, nullptr);
  collect_global_solve(true);
  motion_.begin_session(start, graph_.size());
  window_.clear();
  online_ = {};
  stats_ = {};
  loops_.reset_stats();
}

void Pipeline::link_session_start(std::size_t pose) {
  const SE2& start = graph_.pose(pose);
  const StoredKeyframe* nearest = nullptr;
  double best = std::numeric_limits<double>::infinity();
  for (const StoredKeyframe& k : loops_.keyframes()) {
    const double d = (graph_.pose(k.pose).translation() - start.translation()).norm();
    if (d < best) best = d, nearest = &k;
  }
  loop_factors_.push_back(
      graph_.add_factor(loop_factor(nearest->pose, pose, graph_.pose(nearest->pose).between(start),
                                    config_.loop, config_.global.loop_kernel_width)));
}

void Pipeline::solve_window(std::size_t pose) {
  std::vector<std::size_t> free{pose};
  for (const Keyframe& k : window_.keyframes()) free.push_back(k.pose);
  // The first keyframe of a run is held by the prior; later ones stay free in the window.
  const SolveReport report = window_solver_.solve(graph_, free, config_.solver.window_iterations,
                                                  config_.solver.tolerance);
  stats_.window_iterations += static_cast<std::size_t>(report.iterations);
}

void Pipeline::update_window(std::size_t pose, std::size_t first_factor,
                             std::shared_ptr<const PreparedScan> scan, const Scan& raw,
                             ScanResult* out) {
  const SE2 newest = window_.empty() ? SE2() : graph_.pose(window_.keyframes().back().pose);
  // A scan no registration placed is where the motion model guessed, not known to stand
  // still: it becomes a keyframe, so that the next scans register against what it saw. Held
  // at the newest keyframe instead, a robot that moved on would never be found again.
  if (!out->motion_only && !window_.wants_keyframe(graph_.pose(pose), newest)) {
    if (window_.standing_still(graph_.pose(pose), newest)) {
      // Its pose is known now; later solves would only hold it where it is, and a robot
      // standing still for an hour must not fill the graph with them.
      graph_.remove_factors_from(first_factor);
      out->standing_still = true;
    }
    return;
  }
  out->keyframe = true;
  graph_.set_keyframe(pose, true);
  window_.add({pose, scan});
  keep_and_close_loops(pose, std::move(scan), raw, out);
}

void Pipeline::keep_and_close_loops(std::size_t pose, std::shared_ptr<const PreparedScan> scan,
                                    const Scan& raw, ScanResult* out) {
  const bool first_of_session = starts_continued_session(pose);
  if (!first_of_session && !loops_.wants(graph_.pose(pose), graph_)) return;
  out->kept = true;
  auto map_scan = std::make_shared<const MapScan>(make_map_scan(raw, scan->points));
  std::optional<LoopSearch> search =
      loops_.keep(graph_, pose, std::move(scan), std::move(map_scan),
                  window_.keyframes().front().pose, first_of_session);
  if (!search) return;
  if (!config_.global.background) {
    add_loop_closures(loops_.count(graph_, *search, loops_.verify(*search, parallel_)), out);
    return;
  }
  // The last search, a metre back, not yet taken in (the lag is longer than the robot takes
  // to go a metre): taken in first, waited for if still running.
  collect_loop_search(true, out);
  loop_search_ = std::make_unique<const LoopSearch>(std::move(*search));
  loop_search_started_ = scan_time_;
  const LoopSearch* job = loop_search_.get();
  loop_verdicts_ =
      std::async(std::launch::async, [this, job] { return loops_.verify(*job, loop_parallel_); });
}

Pipeline::Due Pipeline::due(double started) const {
  const double lag = config_.global.background_lag;
  if (lag == 0.0) return Due::if_done;
  return scan_time_ - started >= lag ? Due::wait : Due::not_yet;
}

void Pipeline::collect_loop_search(bool wait, ScanResult* out) {
  if (!loop_verdicts_.valid()) return;
  if (!wait && loop_verdicts_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return;
  const std::vector<LoopVerdict> verdicts = loop_verdicts_.get();  // rethrows what it threw
  const std::unique_ptr<const LoopSearch> done = std::move(loop_search_);
  add_loop_closures(loops_.count(graph_, *done, verdicts), out);
}

void Pipeline::add_loop_closures(const std::vector<LoopClosure>& closures, ScanResult* out) {
  bool disagrees = false;
  for (const LoopClosure& c : closures) {
    const std::size_t id = graph_.add_factor(c.factor);
    loop_factors_.push_back(id);
    disagrees = disagrees || global_.loop_weight(graph_, id) < 1.0;
  }
  if (out) out->loop_closures += closures.size();
  // A closure the estimate already agrees with (within DCS's quadratic zone) would move
  // nothing: the whole graph is solved only for one that does not.
  if (disagrees && request_global_solve() && out) out->corrected = true;
}

bool Pipeline::request_global_solve() {
  if (global_done_.valid()) {
    global_queued_ = true;
    return false;
  }
  copy_global_problem();
  if (!config_.global.background) return collect_global_solve(true);
  GlobalSolve* job = global_solve_.get();
  global_started_ = scan_time_;
  global_done_ = std::async(std::launch::async, [this, job] { solve_global_problem(job); });
  return false;
}

void Pipeline::solve_global_problem(GlobalSolve* job) const {
  Stopwatch clock;
  job->report = global_.solve(job->problem);
  job->seconds = 1e-6 * clock.lap_us();
}

void Pipeline::copy_global_problem() {
  global_solve_ = std::make_unique<GlobalSolve>();
  global_solve_->judged_before = judged_factors_;
  global_solve_->problem = global_.copy_kept(graph_, kept_poses(), loop_factors_, judged_factors_);
  judged_factors_ = graph_.factors().size();
}

bool Pipeline::collect_global_solve(bool wait) {
  if (!global_solve_) return false;
  if (global_done_.valid()) {
    if (!wait && global_done_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
      return false;
    global_done_.get();  // rethrows what the solve threw
  } else {
    solve_global_problem(global_solve_.get());  // synchronous
  }
  const std::unique_ptr<GlobalSolve> done = std::move(global_solve_);
  GlobalOptimizer::apply(done->problem, graph_);
  stats_.last_global = done->report;
  ++stats_.global_solves;
  stats_.global_seconds += done->seconds;
  stats_.global_lag_scans =
      std::max(stats_.global_lag_scans, graph_.size() - done->problem.graph_poses);
  if (global_queued_) {
    global_queued_ = false;
    request_global_solve();
  }
  return true;
}

SolveReport Pipeline::optimize_all() {
  collect_loop_search(true, nullptr);
  global_queued_ = false;  // the solve below takes every closure
  collect_global_solve(true);
  copy_global_problem();
  collect_global_solve(true);
  return global_.solve_between(graph_, kept_poses());
}

std::vector<std::size_t> Pipeline::kept_poses() const {
  std::vector<std::size_t> kept;
  kept.reserve(loops_.keyframes().size());
  for (const StoredKeyframe& k : loops_.keyframes()) kept.push_back(k.pose);
  return kept;
}

std::vector<MapKeyframe> Pipeline::map_keyframes() const {
  std::vector<MapKeyframe> out;
  out.reserve(loops_.keyframes().size());
  for (const auto& k : loops_.keyframes()) out.push_back({graph_.pose(k.pose), k.scan});
  return out;
}

Trajectory Pipeline::trajectory() const {
  Trajectory t;
  for (std::size_t i = session_start(); i < graph_.size(); ++i)
    t.push_back(graph_.time(i), graph_.pose(i));
  return t;
}

}  // namespace a1slam

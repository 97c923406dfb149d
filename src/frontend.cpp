#include "a1slam/frontend.hpp"

#include <algorithm>
#include <cmath>

namespace a1slam {

const char* to_string(Anchor anchor) {
  switch (anchor) {
    case Anchor::prediction:
      return "prediction";
    case Anchor::correlative:
      return "correlative";
    case Anchor::yaw_search:
      return "yaw_search";
    case Anchor::none:
      break;
  }
  return "none";
}

const char* to_string(CorrelativeOutcome outcome) {
  switch (outcome) {
    case CorrelativeOutcome::matched:
      return "matched";
    case CorrelativeOutcome::weak:
      return "weak";
    case CorrelativeOutcome::ambiguous:
      return "ambiguous";
    case CorrelativeOutcome::refused:
      return "refused";
    case CorrelativeOutcome::not_run:
      break;
  }
  return "not_run";
}

CorrelativeSettings FrontEndSettings::search_settings(const CorrelativeSettings& base) const {
  CorrelativeSettings search = base;
  search.turn_cost = turn_cost;
  search.translation_cost = translation_cost;
  return search;
}

FrontEnd::FrontEnd(const PreprocessSettings& preprocess, const GicpSettings& gicp,
                   const MotionSettings& motion, const FrontEndSettings& settings,
                   const CorrelativeSettings& correlative, const PoseGraph& graph,
                   const SlidingWindow& window, const MotionModel& motion_model,
                   const FactorPolicy& policy, const Parallel& parallel)
    : preprocess_(preprocess),
      gicp_(gicp),
      fine_only_(gicp),
      motion_(motion),
      settings_(settings),
      correlative_(settings.search_settings(correlative)),
      graph_(graph),
      window_(window),
      motion_model_(motion_model),
      policy_(policy),
      parallel_(parallel) {
  fine_only_.coarse_correspondence_distance = 0.0;
}

std::shared_ptr<const PreparedScan> FrontEnd::prepare(const Scan& raw,
                                                      const Prediction& predicted) const {
  return std::make_shared<const PreparedScan>(
      preprocess(raw, preprocess_, motion_model_.sweep_motion(predicted.twist, raw)));
}

FrontEndResult FrontEnd::register_scan(const Scan& raw, std::shared_ptr<const PreparedScan> scan,
                                       const Prediction& predicted) const {
  FrontEndResult best = attempt(raw, scan, predicted, Correlative::when_untrusted);
  if (best.anchor == Anchor::prediction && best.correlative == CorrelativeOutcome::not_run &&
      settings_.correlative && !policy_.most_usable(best.registrations)) {
    // Most of the window disagrees with an anchor GICP trusted: the wide search decides.
    FrontEndResult searched = attempt(raw, scan, predicted, Correlative::always);
    if (agreeing(searched.registrations) > agreeing(best.registrations)) best = std::move(searched);
  }
  if (best.anchor != Anchor::none && !policy_.most_usable(best.registrations)) {
    // Most of the window disagrees with the anchor: it found a wrong minimum. Register the
    // window from the plain prediction instead, with the coarse stage.
    FrontEndResult plain;
    plain.prediction = predicted;
    plain.scan = scan;
    plain.registrations = register_window(*scan, predicted.pose, false);
    refuse_implausible(predicted, &plain.registrations);
    plain.correlative = best.correlative;
    if (plain_replaces(best, plain.registrations)) best = std::move(plain);
  }
  std::optional<Eigen::Vector3d> sweep = sweep_correction(best);
  if (!policy_.most_usable(best.registrations) ||
      (sweep && !motion_model_.within_sweep_bounds(*sweep))) {
    // Most of the window disagrees, or agrees on a sweep bent further than a correction
    // mends: a turn burst the prediction missed, registered in a wrong minimum.
    try_turn_rates(raw, predicted, &best);
    sweep = sweep_correction(best);
  }
  if (sweep) deskew_as_measured(*sweep, &best);
  if (predicted.measured && settings_.velocity_registrations > 0)
    best.held = hold_free_direction(predicted, &best);
  if (!best.scan->index) {
    // Deskewed again (as a registration source only, so without an index) and kept so: it is
    // a target from now on.
    auto indexed = std::make_shared<PreparedScan>(*best.scan);
    index_points(indexed.get());
    best.scan = std::move(indexed);
  }
  return best;
}

bool FrontEnd::hold_free_direction(const Prediction& predicted, FrontEndResult* result) const {
  if (result->registrations.empty() || policy_.usable(result->registrations) > 0) return false;
  const RegistrationResult& newest = result->registrations.back();
  if (policy_.judge(newest) != RegistrationOutcome::degenerate) return false;
  // In the newest keyframe's frame, where the registration's information (and so its least
  // constrained direction) is: x and y additive, θ.
  const SE2& keyframe_pose = graph_.pose(window_.keyframes().back().pose);
  const SE2 registered = keyframe_pose.between(result->prediction.pose);
  const SE2 modelled = keyframe_pose.between(predicted.pose);
  const Eigen::Vector3d offset(modelled.x() - registered.x(), modelled.y() - registered.y(),
                               normalize_angle(modelled.theta() - registered.theta()));
  // A scan turned further from the extrapolated velocity than the prediction is trusted: the
  // motion changed, and the velocity measured before it says nothing of how far the robot went
  // (intel, 366.8 s: it slowed to spin in a corridor, and held to its walking speed the spin
  // was placed 0.8 m on). Odometry measures the step itself, turn or not.
  if (!predicted.odometry_step &&
      std::abs(offset.z()) > settings_.trusted_correction_deg * kRadPerDeg)
    return false;
  const Eigen::Vector3d& free = newest.least_constrained;
  const Eigen::Vector3d held =
      Eigen::Vector3d(registered.x(), registered.y(), registered.theta()) + free * free.dot(offset);
  result->prediction.pose = keyframe_pose * SE2(held);
  return true;
}

FrontEndResult FrontEnd::attempt(const Scan& raw, std::shared_ptr<const PreparedScan> scan,
                                 const Prediction& predicted, Correlative correlative) const {
  FrontEndResult result;
  result.prediction = predicted;
  result.scan = std::move(scan);
  if (window_.empty()) return result;
  const SE2& keyframe_pose = graph_.pose(window_.keyframes().back().pose);
  const PreparedScan& prepared = *result.scan;
  const RegistrationResult direct = register_newest(prepared, predicted.pose);
  const bool direct_ok = direct.ok() && plausible(direct, keyframe_pose, predicted);
  // After a gap longer than motion.max_gap the model predicts no turn: nothing bounds how far
  // the robot went, so GICP's answer is always checked.
  const bool predicted_motion = since_last_pose(raw) <= motion_.max_gap;
  const bool direct_trusted = direct_ok && predicted_motion && correlative != Correlative::always &&
                              trusted(keyframe_pose * direct.T_target_source, predicted.pose);
  std::optional<RegistrationResult> anchored;
  if (direct_trusted) {
    anchored = direct, result.anchor = Anchor::prediction;
  } else if (correlative != Correlative::never && settings_.correlative) {
    // GICP failed, or moved further than the prediction is trusted: the wide search decides.
    const auto [pose, outcome] = correlative_pose(prepared, predicted);
    result.correlative = outcome;
    if (pose) {
      const RegistrationResult refined = register_newest(prepared, *pose);
      if (refined.ok() && plausible(refined, keyframe_pose, predicted)) {
        anchored = refined, result.anchor = Anchor::correlative;
      } else {
        result.correlative = CorrelativeOutcome::refused;
      }
    }
  }
  if (!anchored && direct_ok) anchored = direct, result.anchor = Anchor::prediction;
  if (!anchored && !direct_ok) {
    if ((anchored = yaw_search(prepared, predicted))) result.anchor = Anchor::yaw_search;
  }
  if (anchored) settle(raw, *anchored, &result);
  result.registrations =
      register_window(*result.scan, result.prediction.pose, anchored.has_value());
  refuse_implausible(predicted, &result.registrations);
  return result;
}

bool FrontEnd::plain_replaces(const FrontEndResult& anchored,
                              const std::vector<RegistrationResult>& plain) const {
  const double distance = settings_.agreement_distance;
  const double angle = settings_.agreement_angle_deg * kRadPerDeg;
  const std::vector<SE2> plain_placed = placed(plain);
  const std::size_t most = most_within(plain_placed, distance, angle);
  if (most <= agreeing(anchored.registrations)) return false;
  // Where the wide search's anchor makes a factor with the newest keyframe, and the newest's
  // registration from the plain prediction lands on it too, two ways agree on the pose: the
  // plain registrations replace the anchored ones only if their largest agreeing group is there.
  // On fhw (scan 250, in a corridor round a corner) seven older keyframes agreed on a pose
  // 1.5 m along it, and the closures found later locked the error in.
  const RegistrationResult& newest = plain.back();
  if (anchored.anchor != Anchor::correlative ||
      policy_.judge(anchored.registrations.back()) != RegistrationOutcome::factor ||
      policy_.judge(newest) != RegistrationOutcome::factor)
    return true;
  const SE2& anchor = anchored.prediction.pose;
  const SE2 newest_placed = graph_.pose(window_.keyframes().back().pose) * newest.T_target_source;
  if (!anchor.between(newest_placed).within(distance, angle)) return true;
  return count_within(plain_placed, anchor, distance, angle) == most;
}

std::vector<SE2> FrontEnd::placed(const std::vector<RegistrationResult>& registrations) const {
  std::vector<SE2> poses;
  const auto& keyframes = window_.keyframes();
  for (std::size_t i = 0; i < registrations.size(); ++i)
    if (policy_.judge(registrations[i]) == RegistrationOutcome::factor)
      poses.push_back(graph_.pose(keyframes[i].pose) * registrations[i].T_target_source);
  return poses;
}

std::size_t FrontEnd::agreeing(const std::vector<RegistrationResult>& registrations) const {
  return most_within(placed(registrations), settings_.agreement_distance,
                     settings_.agreement_angle_deg * kRadPerDeg);
}

double FrontEnd::since_last_pose(const Scan& raw) const {
  return raw.timestamp - graph_.time(graph_.size() - 1);
}

bool FrontEnd::trusted(const SE2& registered, const SE2& predicted) const {
  return predicted.between(registered)
      .within(settings_.trusted_correction, settings_.trusted_correction_deg * kRadPerDeg);
}

RegistrationResult FrontEnd::register_newest(const PreparedScan& scan, const SE2& from) const {
  const Keyframe& newest = window_.keyframes().back();
  const SE2 guess = graph_.pose(newest.pose).between(from);
  // The guess is usually inside the fine stage's basin, and starting the fine stage from it
  // rather than from the coarse stage's optimum is both cheaper and closer (office loop:
  // 0.087 -> 0.040 m APE); the coarse stage is the fallback.
  RegistrationResult r = register_scans(*newest.scan, scan, guess, fine_only_, &parallel_);
  if (!r.ok()) r = register_scans(*newest.scan, scan, guess, gicp_, &parallel_);
  refuse_slid(guess, &r);
  return r;
}

void FrontEnd::refuse_slid(const SE2& guess, RegistrationResult* registered) const {
  if (registered->ok() && std::abs(guess.between(registered->T_target_source).theta()) >
                              settings_.max_registration_turn_deg * kRadPerDeg)
    registered->status = RegistrationStatus::implausible;
}

std::optional<RegistrationResult> FrontEnd::yaw_search(const PreparedScan& scan,
                                                       const Prediction& predicted) const {
  // A sudden turn (a teleoperated robot, a slipping leg) leaves the constant-velocity guess
  // outside GICP's basin: try yaw offsets, keep the best that registers.
  const Keyframe& newest = window_.keyframes().back();
  const SE2& keyframe_pose = graph_.pose(newest.pose);
  const double widest = search_window(predicted).angular_window_deg;
  std::optional<RegistrationResult> best;
  for (int k = 1; k <= motion_.recovery_yaw_steps && !best; ++k) {
    const double offset_deg = k * motion_.recovery_yaw_step_deg;
    if (offset_deg > widest) break;
    for (const int sign : {1, -1}) {
      const SE2 turned = predicted.pose * SE2(0, 0, sign * offset_deg * kRadPerDeg);
      const SE2 guess = keyframe_pose.between(turned);
      RegistrationResult candidate = register_scans(*newest.scan, scan, guess, gicp_, &parallel_);
      refuse_slid(guess, &candidate);
      if (candidate.ok() && plausible(candidate, keyframe_pose, predicted) &&
          (!best || candidate.inlier_ratio > best->inlier_ratio))
        best = candidate;
    }
  }
  return best;
}

CorrelativeSettings FrontEnd::search_window(const Prediction& predicted) const {
  CorrelativeSettings window = correlative_;
  if (!predicted.odometry_step) return window;
  const SE2& step = *predicted.odometry_step;
  window.linear_window =
      std::min(window.linear_window, motion_.odometry_search_xy +
                                         motion_.odometry_search_share * step.translation().norm());
  window.angular_window_deg =
      std::min(window.angular_window_deg,
               motion_.odometry_search_deg +
                   motion_.odometry_search_share * std::abs(step.theta()) / kRadPerDeg);
  return window;
}

bool FrontEnd::plausible(const RegistrationResult& registered, const SE2& keyframe_pose,
                         const Prediction& predicted) const {
  if (!registered.ok()) return true;
  const CorrelativeSettings window = search_window(predicted);
  const SE2 correction = predicted.pose.between(keyframe_pose * registered.T_target_source);
  // However far the robot went, GICP turning the prediction further than the wide search
  // looks found another minimum (its basin is tens of degrees): on acapulco such a
  // registration, the one factor of its scan, turned a straight walk a quarter turn (10 m APE).
  if (std::abs(correction.theta()) > window.angular_window_deg * kRadPerDeg) return false;
  return !predicted.odometry_step ||
         correction.translation().cwiseAbs().maxCoeff() <= window.linear_window;
}

std::pair<std::optional<SE2>, CorrelativeOutcome> FrontEnd::correlative_pose(
    const PreparedScan& scan, const Prediction& predicted) const {
  // The target: the newest keyframes in the newest one's frame, cropped to what the scan can
  // reach from anywhere in the search window.
  const auto& keyframes = window_.keyframes();
  const SE2& frame = graph_.pose(keyframes.back().pose);
  const SE2 prior = frame.between(predicted.pose);
  const CorrelativeSettings window = search_window(predicted);
  const std::vector<Eigen::Vector2d> source = matching_points(scan);
  double reach = 0.0;
  for (const auto& p : source) reach = std::max(reach, p.norm());
  reach += std::sqrt(2.0) * window.linear_window + window.sigma * 3.0;
  std::vector<Eigen::Vector2d> points;
  const std::size_t count =
      std::min(keyframes.size(), static_cast<std::size_t>(settings_.submap_keyframes));
  for (std::size_t i = keyframes.size() - count; i < keyframes.size(); ++i) {
    const SE2 T_frame_keyframe = frame.between(graph_.pose(keyframes[i].pose));
    for (const auto& p :
         target_points(*keyframes[i].scan, window.resolution, settings_.target_gap_fill)) {
      const Eigen::Vector2d q = T_frame_keyframe * p;
      if ((q - prior.translation()).norm() <= reach) points.push_back(q);
    }
  }
  const CorrelativeMatch m = match(
      CorrelativeTarget(points, window), source, prior, {}, std::nullopt,
      matching_weights(scan, settings_.normal_balance_weight, settings_.normal_balance_share));
  if (!m.found) return {std::nullopt, CorrelativeOutcome::weak};
  if (m.distinct_score > settings_.max_ambiguity * m.score)
    return {std::nullopt, CorrelativeOutcome::ambiguous};
  return {frame * m.T_target_source, CorrelativeOutcome::matched};
}

void FrontEnd::settle(const Scan& raw, const RegistrationResult& registered_result,
                      FrontEndResult* result) const {
  const Keyframe& newest = window_.keyframes().back();
  const SE2& keyframe_pose = graph_.pose(newest.pose);
  const SE2 registered = keyframe_pose * registered_result.T_target_source;
  Prediction& prediction = result->prediction;
  prediction.pose = registered;
  const std::size_t n = graph_.size();
  const double dt = since_last_pose(raw);
  if (!preprocess_.deskew || !(dt > 0.0) || dt > motion_.max_gap) return;
  // The sweep was deskewed with the velocity averaged over the past; where the registration
  // says the robot moved otherwise (a turn burst starting), deskew with the motion just
  // measured. The error of this pose then only feeds its own deskew.
  const Eigen::Vector3d twist = graph_.pose(n - 1).between(registered).log() / dt;
  const double sweep = raw.sweep_duration();
  if (motion_model_.bends_sweep(prediction.twist, twist, sweep)) {
    const SweepMotion before = result->scan->sweep;
    const SweepMotion after = motion_model_.sweep_motion(twist, raw);
    result->scan = std::make_shared<const PreparedScan>(redeskew(*result->scan, after));
    result->redeskewed = true;
    // The registration fitted the sweep as first deskewed; deskewing again moves each point
    // by after(τ)·before(τ)⁻¹, so the pose that fits the new points moves back by about that
    // motion at mid-sweep (the points' mean time). From there, register the new points
    // again: the window's registrations then start within a millimetre or so of their
    // optimum (office loop: 2.7 -> 1.9 GICP iterations each).
    const double mid = 0.5 * sweep;
    prediction.pose = registered * (after.at(mid) * before.at(mid).inverse()).inverse();
    const RegistrationResult again =
        register_scans(*newest.scan, *result->scan, keyframe_pose.between(prediction.pose),
                       fine_only_, &parallel_);
    if (again.ok()) prediction.pose = keyframe_pose * again.T_target_source;
  }
  prediction.twist = twist;
}

std::optional<Eigen::Vector3d> FrontEnd::sweep_correction(const FrontEndResult& result) const {
  if (!preprocess_.deskew || !policy_.most_usable(result.registrations)) return std::nullopt;
  // Only registrations that make factors measure; a wrong one would skew the sweep.
  std::vector<const RegistrationResult*> usable;
  for (const RegistrationResult& r : result.registrations)
    if (policy_.judge(r) == RegistrationOutcome::factor) usable.push_back(&r);
  // Three unknowns more than each pose: one or two registrations (the run's first scans)
  // measure little but their noise.
  constexpr std::size_t kFewest = 3;
  if (usable.size() < kFewest) return std::nullopt;
  return motion_model_.sweep_correction(*result.scan, usable);
}

void FrontEnd::deskew_as_measured(const Eigen::Vector3d& correction, FrontEndResult* result) const {
  const PreparedScan& scan = *result->scan;
  const std::optional<Eigen::Vector3d> twist = motion_model_.measured_sweep_twist(scan, correction);
  if (!twist) return;
  const Eigen::Vector3d moved = *twist - scan.sweep.twist;  // as capped
  PreparedScan mended = redeskew(scan, SweepMotion{*twist, {}});
  index_points(&mended);  // the scan as kept: a target from now on
  result->scan = std::make_shared<const PreparedScan>(std::move(mended));
  for (RegistrationResult& r : result->registrations) {
    if (policy_.judge(r) != RegistrationOutcome::factor) continue;
    r.T_target_source = SE2(r.T_target_source.vector() + pose_step_for_sweep(r, moved));
  }
  result->prediction.twist = *twist;
}

std::vector<RegistrationResult> FrontEnd::register_window(const PreparedScan& scan, const SE2& from,
                                                          bool anchored) const {
  std::vector<const PreparedScan*> targets;
  std::vector<SE2> guesses;
  for (const Keyframe& k : window_.keyframes()) {
    targets.push_back(k.scan.get());
    guesses.push_back(graph_.pose(k.pose).between(from));
  }
  // After an anchor the guesses are already in the fine stage's basin.
  std::vector<RegistrationResult> registered =
      register_many(targets, scan, guesses, anchored ? fine_only_ : gicp_, parallel_);
  for (std::size_t i = 0; i < registered.size(); ++i) refuse_slid(guesses[i], &registered[i]);
  return registered;
}

void FrontEnd::refuse_implausible(const Prediction& predicted,
                                  std::vector<RegistrationResult>* registered) const {
  const auto& keyframes = window_.keyframes();
  for (std::size_t i = 0; i < registered->size(); ++i) {
    RegistrationResult& r = (*registered)[i];
    if (!plausible(r, graph_.pose(keyframes[i].pose), predicted))
      r.status = RegistrationStatus::implausible;
  }
}

void FrontEnd::try_turn_rates(const Scan& raw, const Prediction& predicted,
                              FrontEndResult* best) const {
  // With a gyro or odometry the turn is measured, not guessed; and only a sweep (beams spread
  // in time) that follows the last closely is bent by a turn burst the model missed.
  const double dt = since_last_pose(raw);
  if (motion_.turn_rate_steps <= 0 || best->registrations.empty() ||
      motion_model_.measures_turns() || dt > motion_.max_gap || !(raw.sweep_duration() > 0.0))
    return;
  // A turn burst that began after the last scan bends this sweep and moved its start: both
  // the deskew and the prediction are off. Try the scan as if the robot had been turning
  // faster or slower since the last scan, and keep the hypothesis that the most of the window
  // agrees with (on a tie the one nearest the prediction: breaking ties by fitness instead
  // chose wrong turns on the 5 Hz aggressive presets).
  std::size_t most = agreeing(best->registrations);
  for (int k = 1; k <= motion_.turn_rate_steps; ++k) {
    for (const int sign : {1, -1}) {
      const double offset = sign * k * motion_.turn_rate_step;
      Prediction trial = predicted;
      trial.twist.z() += offset;
      trial.pose = predicted.pose * SE2(0.0, 0.0, offset * dt);
      FrontEndResult candidate = attempt(raw, prepare(raw, trial), trial, Correlative::never);
      const std::size_t agree = agreeing(candidate.registrations);
      if (agree <= most) continue;
      most = agree;
      candidate.turn_hypothesis = true;
      candidate.correlative = best->correlative;
      *best = std::move(candidate);
    }
  }
}

}  // namespace a1slam

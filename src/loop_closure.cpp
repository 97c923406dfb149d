#include "a1slam/loop_closure.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>

#include "settings_check.hpp"

namespace a1slam {

const char* to_string(LoopRejection rejection) {
  switch (rejection) {
    case LoopRejection::weak:
      return "weak";
    case LoopRejection::ambiguous:
      return "ambiguous";
    case LoopRejection::not_refined:
      return "not refined";
    case LoopRejection::few_inliers:
      return "few inliers";
    case LoopRejection::poor_fit:
      return "poor fit";
    case LoopRejection::unconfirmed:
      return "unconfirmed";
    case LoopRejection::degenerate:
      return "degenerate";
    case LoopRejection::implausible:
      return "implausible";
  }
  return "unknown";
}

void validate(const LoopSettings& s) {
  using settings_check::non_negative;
  using settings_check::positive;
  const auto share = settings_check::unit_interval;
  const auto require = [](bool ok, const char* field, const char* rule) {
    settings_check::require(ok, (std::string("loop.") + field).c_str(), rule);
  };
  require(non_negative(s.keyframe_distance), "keyframe_distance", "must be >= 0");
  require(non_negative(s.keyframe_angle_deg), "keyframe_angle_deg", "must be >= 0");
  require(non_negative(s.min_travel), "min_travel", "must be >= 0");
  require(positive(s.search_radius), "search_radius", "must be > 0");
  require(non_negative(s.radius_growth), "radius_growth", "must be >= 0");
  require(positive(s.scan_only_search_radius), "scan_only_search_radius", "must be > 0");
  require(s.max_search_radius >= std::max(s.search_radius, s.scan_only_search_radius) &&
              std::isfinite(s.max_search_radius),
          "max_search_radius", "must be >= loop.search_radius and loop.scan_only_search_radius");
  require(s.angular_window_deg >= 0.0 && s.angular_window_deg <= 180.0, "angular_window_deg",
          "must be in 0..180");
  require(non_negative(s.attempt_distance), "attempt_distance", "must be >= 0");
  require(non_negative(s.settled_attempt_distance), "settled_attempt_distance", "must be >= 0");
  require(non_negative(s.settled_translation), "settled_translation", "must be >= 0");
  require(non_negative(s.settled_rotation_deg), "settled_rotation_deg", "must be >= 0");
  require(s.max_candidates >= 1, "max_candidates", "must be >= 1");
  require(s.submap_keyframes >= 0, "submap_keyframes", "must be >= 0");
  require(share(s.min_score), "min_score", "must be in 0..1");
  require(share(s.max_ambiguity), "max_ambiguity", "must be in 0..1");
  require(share(s.min_inlier_ratio), "min_inlier_ratio", "must be in 0..1");
  require(positive(s.max_fitness), "max_fitness", "must be > 0");
  require(share(s.min_degeneracy), "min_degeneracy", "must be in 0..1");
  require(positive(s.sigma_xy), "sigma_xy", "must be > 0");
  require(positive(s.sigma_theta_deg), "sigma_theta_deg", "must be > 0");
  require(non_negative(s.place_search_every), "place_search_every", "must be >= 0");
  validate(s.place_descriptor, "loop.place_");
  require(s.place_keyframes >= 0, "place_keyframes", "must be >= 0");
  require(s.alike_places >= 0, "alike_places", "must be >= 0");
  require(positive(s.place_spacing), "place_spacing", "must be > 0");
  require(s.max_place_candidates >= 1, "max_place_candidates", "must be >= 1");
  require(positive(s.place_linear_window), "place_linear_window", "must be > 0");
  require(positive(s.place_resolution), "place_resolution", "must be > 0");
  require(share(s.place_min_score), "place_min_score", "must be in 0..1");
  require(share(s.place_max_ambiguity), "place_max_ambiguity", "must be in 0..1");
  require(positive(s.place_confirm_travel), "place_confirm_travel", "must be > 0");
  require(positive(s.place_confirm_distance), "place_confirm_distance", "must be > 0");
  require(positive(s.place_confirm_angle_deg), "place_confirm_angle_deg", "must be > 0");
  require(positive(s.place_max_turn_per_m), "place_max_turn_per_m", "must be > 0");
  require(s.place_max_shift_share >= 0.0, "place_max_shift_share", "must be >= 0");
  require(share(s.place_min_degeneracy), "place_min_degeneracy", "must be in 0..1");
}

LoopCloser::LoopCloser(const LoopSettings& loop, const PreprocessSettings& preprocess,
                       const GicpSettings& gicp, const CorrelativeSettings& correlative,
                       double loop_kernel_width, const Parallel& parallel)
    : settings_(loop),
      preprocess_(preprocess),
      gicp_(gicp),
      correlative_(correlative),
      kernel_width_(loop_kernel_width),
      parallel_(parallel) {
  validate(settings_);
  gicp_.coarse_correspondence_distance = 0.0;  // the match is within the fine stage's basin
  correlative_.min_score = settings_.min_score;
  correlative_.angular_window_deg = settings_.angular_window_deg;
}

void LoopCloser::restore(LoopCloserState state) {
  kept_ = std::move(state.kept);
  travel_at_search_ = state.travel_at_search;
  stats_ = std::move(state.stats);
}

Factor loop_factor(std::size_t from, std::size_t to, const SE2& T_from_to,
                   const LoopSettings& settings, double kernel_width) {
  Factor f;
  f.kind = FactorKind::loop;
  f.from = from;
  f.to = to;
  f.measurement = T_from_to;
  f.information = information_from_sigmas(settings.sigma_xy, settings.sigma_xy,
                                          settings.sigma_theta_deg * kRadPerDeg);
  f.kernel = RobustKernel::dcs;
  f.kernel_width = kernel_width;
  return f;
}

bool LoopCloser::wants(const SE2& pose, const PoseGraph& graph) const {
  if (kept_.empty()) return true;
  const SE2 moved = graph.pose(kept_.back().pose).between(pose);
  return moved.translation().norm() >= settings_.keyframe_distance ||
         std::abs(moved.theta()) >= settings_.keyframe_angle_deg * kRadPerDeg;
}

std::vector<double> LoopCloser::graph_distances(const PoseGraph& graph) const {
  const std::size_t n = kept_.size();
  const auto kept_index = [&](std::size_t pose) -> std::optional<std::size_t> {
    const auto it =
        std::lower_bound(kept_.begin(), kept_.end(), pose,
                         [](const StoredKeyframe& k, std::size_t p) { return k.pose < p; });
    if (it == kept_.end() || it->pose != pose) return std::nullopt;
    return static_cast<std::size_t>(it - kept_.begin());
  };
  // Dijkstra from the newest keyframe: the kept keyframes are a chain (a loop factor is a
  // shortcut of no length), so the graph is sparse and this costs little beside a search.
  std::vector<double> distance(n, std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> frontier;
  distance[n - 1] = 0.0;
  frontier.emplace(0.0, n - 1);
  while (!frontier.empty()) {
    const auto [d, i] = frontier.top();
    frontier.pop();
    if (d > distance[i]) continue;
    const auto reach = [&, from = d](std::size_t j, double step) {
      if (from + step < distance[j]) frontier.emplace(distance[j] = from + step, j);
    };
    if (i > 0) reach(i - 1, kept_[i].travel - kept_[i - 1].travel);
    if (i + 1 < n) reach(i + 1, kept_[i + 1].travel - kept_[i].travel);
    for (const std::size_t f : graph.factors_of(kept_[i].pose)) {
      const Factor& factor = graph.factors()[f];
      if (factor.kind != FactorKind::loop) continue;
      if (const auto j = kept_index(factor.from == kept_[i].pose ? factor.to : factor.from))
        reach(*j, 0.0);
    }
  }
  return distance;
}

std::optional<LoopSearch> LoopCloser::keep(const PoseGraph& graph, std::size_t pose,
                                           std::shared_ptr<const PreparedScan> scan,
                                           std::shared_ptr<const MapScan> map_scan,
                                           std::size_t oldest_window_pose, bool first_of_session) {
  double travel = 0.0;
  if (!kept_.empty()) {
    travel = kept_.back().travel +
             (graph.pose(pose).translation() - graph.pose(kept_.back().pose).translation()).norm();
    if (first_of_session) travel += settings_.min_travel;
  }
  kept_.push_back({pose, travel, std::move(map_scan), {}});
  kept_.back().place = describe_newest(graph);
  if (!settings_.enabled || travel - travel_at_search_ < settings_.attempt_distance)
    return std::nullopt;
  const double every = settings_.place_search_every;
  const bool place_search_due =
      every > 0.0 && std::floor(travel_at_search_ / every) != std::floor(travel / every);
  travel_at_search_ = travel;
  ++stats_.searches;
  const std::vector<double> along = graph_distances(graph);
  LoopSearch search;
  search.candidates = candidates(graph, along, oldest_window_pose);
  if (search.candidates.empty() && place_search_due) {
    search.candidates =
        place_candidates(along, oldest_window_pose, static_cast<std::size_t>(travel / every));
    if (!search.candidates.empty()) ++stats_.place_searches;
  }
  for (Candidate& candidate : search.candidates) copy_out(graph, &candidate);
  search.newest_pose = pose;
  search.scan = std::move(scan);
  return search;
}

std::vector<LoopVerdict> LoopCloser::verify(const LoopSearch& search,
                                            const Parallel& parallel) const {
  std::vector<LoopVerdict> verdicts(search.candidates.size());
  parallel.for_each(verdicts.size(), [&](std::size_t i) {
    verdicts[i] = verify(search.candidates[i], search.newest_pose, *search.scan, parallel);
  });
  return verdicts;
}

std::vector<LoopClosure> LoopCloser::count(const PoseGraph& graph, const LoopSearch& search,
                                           const std::vector<LoopVerdict>& verdicts) {
  std::vector<LoopClosure> accepted;
  for (std::size_t i = 0; i < verdicts.size(); ++i) {
    ++stats_.candidates;
    if (!verdicts[i].closure) {
      ++stats_.rejected[verdicts[i].rejection];
      continue;
    }
    accepted.push_back(*verdicts[i].closure);
    if (search.candidates[i].place) ++stats_.place_accepted;
  }
  stats_.accepted += accepted.size();
  const auto agreed = [&](const LoopClosure& c) {
    const SE2 off =
        c.factor.measurement.between(graph.pose(c.factor.from).between(graph.pose(c.factor.to)));
    return off.within(settings_.settled_translation, settings_.settled_rotation_deg * kRadPerDeg);
  };
  if (!accepted.empty() && std::all_of(accepted.begin(), accepted.end(), agreed))
    travel_at_search_ +=
        std::max(0.0, settings_.settled_attempt_distance - settings_.attempt_distance);
  return accepted;
}

std::vector<LoopClosure> LoopCloser::add(const PoseGraph& graph, std::size_t pose,
                                         std::shared_ptr<const PreparedScan> scan,
                                         std::shared_ptr<const MapScan> map_scan,
                                         std::size_t oldest_window_pose, bool first_of_session) {
  const std::optional<LoopSearch> search =
      keep(graph, pose, std::move(scan), std::move(map_scan), oldest_window_pose, first_of_session);
  if (!search) return {};
  return count(graph, *search, verify(*search, parallel_));
}

bool LoopCloser::confirmed(const Candidate& candidate, const CorrelativeTarget& place,
                           const SE2& T_place_newest) const {
  for (const auto& [earlier, T_newest_earlier] : candidate.earlier) {
    const SE2 expected = T_place_newest * T_newest_earlier;
    // The best alone, searched where the path puts it, as a near candidate is: a near
    // closure's score will do.
    const CorrelativeMatch m =
        match(place, earlier->points_in(), expected, {0, 1.0}, settings_.min_score);
    if (!m.found) continue;  // it saw nothing of the place: the next one back decides
    return expected.between(m.T_target_source)
        .within(settings_.place_confirm_distance, settings_.place_confirm_angle_deg * kRadPerDeg);
  }
  return false;
}

void LoopCloser::copy_out(const PoseGraph& graph, Candidate* candidate) const {
  const std::size_t centre = candidate->kept;
  candidate->pose = kept_[centre].pose;
  const SE2& frame = graph.pose(candidate->pose);
  const std::size_t spacing = static_cast<std::size_t>(settings_.submap_keyframes);
  const std::size_t first = centre > spacing ? centre - spacing : 0;
  const std::size_t last = std::min(kept_.size() - 2, centre + spacing);  // not the newest
  for (std::size_t i = first; i <= last; ++i)
    candidate->submap.emplace_back(frame.between(graph.pose(kept_[i].pose)), kept_[i].scan);
  const StoredKeyframe& newest = kept_.back();
  candidate->estimated = frame.between(graph.pose(newest.pose));
  if (!candidate->place) return;
  // The kept keyframes loop.place_confirm_travel to twice that before the newest, latest first.
  for (std::size_t i = kept_.size() - 1; i-- > 0;) {
    const double back = newest.travel - kept_[i].travel;
    if (back > 2.0 * settings_.place_confirm_travel) break;
    if (back >= settings_.place_confirm_travel)
      candidate->earlier.emplace_back(kept_[i].scan,
                                      graph.pose(newest.pose).between(graph.pose(kept_[i].pose)));
  }
}

bool LoopCloser::may_close(std::size_t i, std::size_t oldest_window_pose) const {
  return i + 1 < kept_.size() && kept_[i].pose < oldest_window_pose &&
         kept_.back().travel - kept_[i].travel >= settings_.min_travel;
}

std::vector<LoopCloser::Candidate> LoopCloser::candidates(const PoseGraph& graph,
                                                          const std::vector<double>& along,
                                                          std::size_t oldest_window_pose) const {
  const StoredKeyframe& newest = kept_.back();
  const Eigen::Vector2d at = graph.pose(newest.pose).translation();
  const auto& factors = graph.factors_of(newest.pose);
  const bool odometry = std::any_of(factors.begin(), factors.end(), [&](std::size_t f) {
    return graph.factors()[f].kind == FactorKind::odometry;
  });
  const double base = odometry ? settings_.search_radius : settings_.scan_only_search_radius;
  std::vector<std::pair<double, Candidate>> near;  // (distance, candidate)
  for (std::size_t i = 0; may_close(i, oldest_window_pose); ++i) {
    const StoredKeyframe& k = kept_[i];
    const double radius =
        std::min(settings_.max_search_radius, base + settings_.radius_growth * along[i]);
    const double distance = (graph.pose(k.pose).translation() - at).norm();
    if (distance <= radius) near.push_back({distance, Candidate(i, radius, along[i], false)});
  }
  std::sort(near.begin(), near.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Candidate> ranked;
  for (const auto& entry : near) ranked.push_back(entry.second);
  return apart(ranked, settings_.max_candidates);
}

std::vector<LoopCloser::Candidate> LoopCloser::apart(const std::vector<Candidate>& ranked,
                                                     int most) const {
  std::vector<Candidate> chosen;
  const auto spacing = static_cast<std::size_t>(settings_.submap_keyframes);
  for (const Candidate& candidate : ranked) {
    const bool overlaps = std::any_of(chosen.begin(), chosen.end(), [&](const Candidate& c) {
      const std::size_t i = candidate.kept;
      return (i > c.kept ? i - c.kept : c.kept - i) <= spacing;
    });
    if (overlaps) continue;
    chosen.push_back(candidate);
    if (chosen.size() >= static_cast<std::size_t>(most)) break;
  }
  return chosen;
}

PlaceDescriptor LoopCloser::describe_newest(const PoseGraph& graph) const {
  const std::size_t newest = kept_.size() - 1;
  const auto before = static_cast<std::size_t>(settings_.place_keyframes);
  const SE2& frame = graph.pose(kept_[newest].pose);
  std::vector<Eigen::Vector2d> points;
  for (std::size_t i = newest > before ? newest - before : 0; i <= newest; ++i) {
    const std::vector<Eigen::Vector2d> sweep =
        kept_[i].scan->points_in(frame.between(graph.pose(kept_[i].pose)));
    points.insert(points.end(), sweep.begin(), sweep.end());
  }
  return PlaceDescriptor(points, settings_.place_descriptor);
}

std::vector<LoopCloser::Candidate> LoopCloser::place_candidates(const std::vector<double>& along,
                                                                std::size_t oldest_window_pose,
                                                                std::size_t turn) const {
  std::vector<const PlaceDescriptor*> descriptors;
  for (std::size_t i = 0; may_close(i, oldest_window_pose); ++i)
    descriptors.push_back(&kept_[i].place);
  // Neighbours of a good match look alike too: enough are ranked that, kept a submap apart,
  // loop.alike_places remain.
  const auto alike_count = static_cast<std::size_t>(settings_.alike_places);
  std::vector<Candidate> ranked;
  for (const PlaceMatch& m : closest_places(kept_.back().place, descriptors,
                                            alike_count * (2 * settings_.submap_keyframes + 1)))
    ranked.emplace_back(m.index, settings_.place_linear_window, along[m.index], true,
                        m.comparison.yaw);
  std::vector<Candidate> chosen =
      apart(ranked, std::min(settings_.alike_places, settings_.max_place_candidates));
  const std::size_t alike = chosen.size();
  const std::size_t most = static_cast<std::size_t>(settings_.max_place_candidates) - alike;
  if (most == 0) return chosen;
  std::vector<std::size_t> places;
  double last_travel = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    if (kept_[i].travel - last_travel < settings_.place_spacing) continue;
    last_travel = kept_[i].travel;
    places.push_back(i);
  }
  // Every stride-th place, a different share each turn: the work per search stays bounded
  // however long the run, and successive searches still reach every place.
  const std::size_t stride = (places.size() + most - 1) / most;
  for (std::size_t j = stride > 0 ? turn % stride : 0; j < places.size(); j += stride) {
    const auto taken = [&](const Candidate& c) { return c.kept == places[j]; };
    if (std::none_of(chosen.begin(), chosen.begin() + static_cast<std::ptrdiff_t>(alike), taken))
      chosen.emplace_back(places[j], settings_.place_linear_window, along[places[j]], true);
  }
  return chosen;
}

LoopVerdict LoopCloser::verify(const Candidate& candidate, std::size_t newest_pose,
                               const PreparedScan& scan, const Parallel& parallel) const {
  const auto reject = [](LoopRejection why) { return LoopVerdict{std::nullopt, why}; };
  // The submap: kept keyframes either side of the candidate, in the candidate's frame.
  std::vector<SubmapSweep> sweeps;
  std::vector<Eigen::Vector2d> points;
  for (const auto& [T_frame_kept, kept_scan] : candidate.submap) {
    const SubmapSweep& sweep = sweeps.emplace_back(
        SubmapSweep{T_frame_kept.translation(), kept_scan->points_in(T_frame_kept)});
    points.insert(points.end(), sweep.points.begin(), sweep.points.end());
  }
  CorrelativeSettings search = correlative_;
  search.linear_window = candidate.radius;
  const SE2& estimated = candidate.estimated;
  SE2 prior = estimated;
  double max_ambiguity = settings_.max_ambiguity;
  if (candidate.place) {  // on the place itself, in every rotation unless the descriptors tell
    prior = SE2(0.0, 0.0, candidate.heading.value_or(prior.theta()));
    if (!candidate.heading) search.angular_window_deg = 180.0;
    search.min_score = settings_.place_min_score;
    search.resolution = settings_.place_resolution;
    max_ambiguity = settings_.place_max_ambiguity;
  }
  const CorrelativeTarget grid(points, search);
  // Rivals below the ambiguity bound could not reject the closure: not searched for.
  const CorrelativeMatch m = match(grid, scan.points, prior, {1, max_ambiguity});
  if (!m.found) return reject(LoopRejection::weak);
  if (m.distinct_score > max_ambiguity * m.score) return reject(LoopRejection::ambiguous);
  const PreparedScan target = prepare_submap(sweeps, preprocess_);
  const RegistrationResult r = register_scans(target, scan, m.T_target_source, gicp_, &parallel);
  if (!r.ok()) return reject(LoopRejection::not_refined);
  if (r.inlier_ratio < settings_.min_inlier_ratio) return reject(LoopRejection::few_inliers);
  if (r.fitness > settings_.max_fitness) return reject(LoopRejection::poor_fit);
  const bool corridor = r.degeneracy < settings_.min_degeneracy;
  if (corridor && (!candidate.place || r.degeneracy < settings_.place_min_degeneracy))
    return reject(LoopRejection::degenerate);
  if (candidate.place) {
    const double turn = std::abs(estimated.between(r.T_target_source).theta());
    const double most =
        std::max(settings_.angular_window_deg, settings_.place_max_turn_per_m * candidate.along);
    if (turn > most * kRadPerDeg) return reject(LoopRejection::implausible);
    // In the candidate's frame; a corridor's axis, which the closure will not hold, left out.
    Eigen::Vector2d shift = r.T_target_source.translation() - estimated.translation();
    if (corridor) {
      const Eigen::Vector2d axis = r.least_constrained.head<2>().normalized();
      shift -= axis * axis.dot(shift);
    }
    const double lever = 2.0 * std::sin(0.5 * turn);
    const double most_shift = std::max(settings_.place_linear_window,
                                       (lever + settings_.place_max_shift_share) * candidate.along);
    if (shift.norm() > most_shift) return reject(LoopRejection::implausible);
    if (!confirmed(candidate, grid, r.T_target_source)) return reject(LoopRejection::unconfirmed);
  }
  LoopClosure closure;
  closure.factor =
      loop_factor(candidate.pose, newest_pose, r.T_target_source, settings_, kernel_width_);
  if (corridor)
    closure.factor.information =
        weakened_along(closure.factor.information, r.least_constrained, 0.0);
  closure.score = m.score;
  closure.fitness = r.fitness;
  return {closure, {}};
}

}  // namespace a1slam

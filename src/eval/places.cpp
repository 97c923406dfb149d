#include "a1slam/eval/places.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "a1slam/eval/metrics.hpp"

namespace a1slam::eval {

namespace {

struct Place {
  SE2 pose;  ///< by the reference
  double travel = 0.0;
  PlaceDescriptor descriptor;
};

// The keyframes a loop closer keeps of the scans at the reference's poses, with the places it
// describes (it searches for nothing: loop closure is off).
std::vector<Place> describe_places(const std::vector<TimedPoints>& scans,
                                   const Trajectory& reference, const PlaceRecallSettings& s) {
  LoopSettings keep_only = s.loop;
  keep_only.enabled = false;
  const Parallel parallel;
  LoopCloser closer(keep_only, {}, {}, {}, 1.0, parallel);
  PoseGraph graph;
  for (const TimedPoints& scan : scans) {
    const auto at = nearest_pose(reference, scan.time, s.max_dt);
    if (!at || !closer.wants(reference[*at].pose, graph)) continue;
    const std::size_t pose = graph.add_pose(scan.time, reference[*at].pose, true);
    auto map_scan = std::make_shared<MapScan>();
    for (const Eigen::Vector2d& p : scan.points) map_scan->points.push_back(p.cast<float>());
    closer.add(graph, pose, std::make_shared<const PreparedScan>(), std::move(map_scan), pose);
  }
  std::vector<Place> places;
  for (const StoredKeyframe& k : closer.keyframes())
    places.push_back({graph.pose(k.pose), k.travel, k.place});
  return places;
}

}  // namespace

PlaceRecallResult place_recall(const std::vector<TimedPoints>& scans, const Trajectory& reference,
                               const PlaceRecallSettings& s) {
  validate(s.loop);
  if (!(s.revisit_distance > 0.0) || s.candidates == 0 ||
      !(s.precision > 0.0 && s.precision <= 1.0))
    throw std::invalid_argument(
        "places: revisit_distance must be > 0, candidates >= 1, precision in (0, 1]");
  const std::vector<Place> places = describe_places(scans, reference, s);
  if (places.empty()) throw std::invalid_argument("places: no scan has a reference pose");
  PlaceRecallResult result;
  result.places = places.size();
  const auto right = [&](const Place& query, const Place& place, double yaw) {
    const SE2 T = place.pose.between(query.pose);
    return T.translation().norm() <= s.revisit_distance &&
           std::abs(std::remainder(T.theta() - yaw, 2.0 * std::numbers::pi)) <=
               s.max_yaw_error_deg * kRadPerDeg;
  };
  std::vector<std::pair<double, bool>> best_matches;  // (distance, right) of every query's best
  std::vector<const PlaceDescriptor*> older;
  std::size_t behind = 0;  // places [0, behind) are min_travel or more behind the query
  for (const Place& query : places) {
    while (behind < places.size() && query.travel - places[behind].travel >= s.loop.min_travel)
      older.push_back(&places[behind++].descriptor);
    if (older.empty()) continue;
    ++result.queries;
    const bool revisit = std::any_of(places.begin(), places.begin() + behind, [&](const Place& p) {
      return (p.pose.translation() - query.pose.translation()).norm() <= s.revisit_distance;
    });
    const std::vector<PlaceMatch> matches = closest_places(query.descriptor, older, s.candidates);
    if (matches.empty()) continue;
    const auto is_right = [&](const PlaceMatch& m) {
      return right(query, places[m.index], m.comparison.yaw);
    };
    best_matches.emplace_back(matches.front().comparison.distance, is_right(matches.front()));
    if (!revisit) continue;
    ++result.revisits;
    result.best_right += is_right(matches.front());
    result.among_right += std::any_of(matches.begin(), matches.end(), is_right);
  }
  if (result.revisits == 0) return result;
  const double revisits = static_cast<double>(result.revisits);
  result.recall_best = result.best_right / revisits;
  result.recall_among = result.among_right / revisits;
  std::sort(best_matches.begin(), best_matches.end());
  std::size_t taken_right = 0;
  for (std::size_t k = 0; k < best_matches.size(); ++k) {
    taken_right += best_matches[k].second;
    const bool last_of_distance =
        k + 1 == best_matches.size() || best_matches[k + 1].first > best_matches[k].first;
    if (!last_of_distance || taken_right < s.precision * static_cast<double>(k + 1)) continue;
    if (taken_right / revisits > result.recall_at_precision) {
      result.recall_at_precision = taken_right / revisits;
      result.distance_at_precision = best_matches[k].first;
    }
  }
  return result;
}

}  // namespace a1slam::eval

#include "a1slam/eval/consistency.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
// nanoflann 1.4's dynamic index copies trees whose bounding box is set only when built.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <nanoflann.hpp>
#include <stdexcept>

namespace a1slam::eval {

namespace {

struct WorldScan {
  double time = 0.0;
  std::vector<Eigen::Vector2d> points;
};

// The points inserted so far, for nanoflann's dynamic index.
struct Inserted {
  std::vector<Eigen::Vector2d> points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return points[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using DynamicTree =
    nanoflann::KDTreeSingleIndexDynamicAdaptor<nanoflann::L2_Simple_Adaptor<double, Inserted>,
                                               Inserted, 2>;

// For every point of every scan, in scan order, the squared distance to the nearest point of
// the scans at least min_time_apart earlier (`forward`) or later; infinity where there is none.
// Scans are taken in time order and inserted into the tree as they fall out of the time window.
std::vector<std::vector<double>> nearest_apart(const std::vector<WorldScan>& scans,
                                               double min_time_apart, bool forward) {
  std::vector<std::vector<double>> nearest(scans.size());
  Inserted inserted;
  DynamicTree tree(2, inserted, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const std::size_t n = scans.size();
  const auto at = [&](std::size_t k) -> const WorldScan& { return scans[forward ? k : n - 1 - k]; };
  std::size_t next = 0;  // the next scan to insert, in pass order
  for (std::size_t k = 0; k < n; ++k) {
    const WorldScan& query = at(k);
    for (; next < k && std::abs(query.time - at(next).time) >= min_time_apart; ++next) {
      const WorldScan& old = at(next);
      if (old.points.empty()) continue;
      const std::size_t first = inserted.points.size();
      inserted.points.insert(inserted.points.end(), old.points.begin(), old.points.end());
      tree.addPoints(static_cast<std::uint32_t>(first),
                     static_cast<std::uint32_t>(inserted.points.size() - 1));
    }
    std::vector<double>& out = nearest[forward ? k : n - 1 - k];
    out.assign(query.points.size(), std::numeric_limits<double>::infinity());
    if (inserted.points.empty()) continue;
    for (std::size_t i = 0; i < query.points.size(); ++i) {
      std::size_t index = 0;
      double squared = 0.0;
      nanoflann::KNNResultSet<double> result(1);
      result.init(&index, &squared);
      tree.findNeighbors(result, query.points[i].data(), nanoflann::SearchParams());
      out[i] = squared;
    }
  }
  return nearest;
}

}  // namespace

#pragma GCC diagnostic pop

TimedPoints timed_points(const Scan& scan) {
  const ScanPoints cloud = scan.to_points();
  const bool timed = scan.sweep_duration() > 0.0;
  TimedPoints out{scan.timestamp, {}, {}};
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.valid[i]) continue;
    out.points.push_back(cloud.points[i]);
    if (timed) out.offsets.push_back(scan.relative_times[i]);
  }
  return out;
}

ConsistencyResult consistency(const std::vector<TimedPoints>& scans, const Trajectory& trajectory,
                              const ConsistencySettings& settings) {
  if (!(settings.min_time_apart > 0.0) || !(settings.max_distance > 0.0) ||
      !(settings.max_dt >= 0.0)) {
    throw std::invalid_argument(
        "consistency: min_time_apart and max_distance must be > 0, max_dt >= 0");
  }
  ConsistencyResult result;
  std::vector<WorldScan> world;
  for (const TimedPoints& scan : scans) {
    const auto pose = nearest_pose(trajectory, scan.time, settings.max_dt);
    if (!pose) {
      ++result.scans_without_pose;
      continue;
    }
    if (!world.empty() && scan.time < world.back().time)
      throw std::invalid_argument("consistency: scans are not in time order");
    if (!scan.offsets.empty() && scan.offsets.size() != scan.points.size())
      throw std::invalid_argument("consistency: a scan has points and offsets of different counts");
    WorldScan w{scan.time, {}};
    w.points.reserve(scan.points.size());
    const SE2& at_start = trajectory[*pose].pose;
    for (std::size_t i = 0; i < scan.points.size(); ++i) {
      const std::optional<SE2> moved =
          scan.offsets.empty() ? std::nullopt : trajectory.interpolate(scan.time + scan.offsets[i]);
      w.points.push_back((moved ? *moved : at_start) * scan.points[i]);
    }
    result.points += w.points.size();
    world.push_back(std::move(w));
  }
  result.scans = world.size();
  if (world.empty()) throw std::invalid_argument("consistency: no scan has a trajectory pose");
  const auto earlier = nearest_apart(world, settings.min_time_apart, true);
  const auto later = nearest_apart(world, settings.min_time_apart, false);
  const double bound = settings.max_distance * settings.max_distance;
  std::vector<double> distances;
  for (std::size_t s = 0; s < world.size(); ++s) {
    for (std::size_t i = 0; i < world[s].points.size(); ++i) {
      const double squared = std::min(earlier[s][i], later[s][i]);
      if (squared <= bound) distances.push_back(std::sqrt(squared));
    }
  }
  result.with_neighbour = distances.size();
  result.share = result.points > 0
                     ? static_cast<double>(distances.size()) / static_cast<double>(result.points)
                     : 0.0;
  result.distance = summarize(std::move(distances));
  return result;
}

}  // namespace a1slam::eval

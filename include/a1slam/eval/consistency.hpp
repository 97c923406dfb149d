// eval/consistency.hpp — map consistency without ground truth: how well the scans of a revisit
// land on what was seen the first time. For every scan point, placed in the world by the
// trajectory, the distance to the nearest point of any scan taken long before or after (a
// revisit, not the same pass); a doubled wall shows as distances that grow with its offset. Points
// with no such neighbour within a bound (places seen once) are left out and counted.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/scan.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam::eval {

/// One scan's points in its sensor frame and its time.
struct TimedPoints {
  double time = 0.0;  ///< s, the scan's (start of its sweep)
  std::vector<Eigen::Vector2d> points;
  /// s after `time` each point was measured, or empty when all were at once. A point is placed
  /// with the trajectory interpolated at its own time (motion during the sweep would otherwise
  /// smear the walls by as much as the robot moves in a sweep).
  std::vector<double> offsets;
};

/// The valid beams of a scan, with their times.
TimedPoints timed_points(const Scan& scan);

struct ConsistencySettings {
  double min_time_apart = 30.0;  ///< s; only points of scans at least this far in time count
  double max_distance = 0.3;     ///< m; points whose nearest revisit point is further: left out
  double max_dt = 0.01;          ///< s, between a scan and the trajectory pose it takes
};

struct ConsistencyResult {
  std::size_t scans = 0;  ///< with a trajectory pose
  std::size_t scans_without_pose = 0;
  std::size_t points = 0;          ///< of those scans
  std::size_t with_neighbour = 0;  ///< points with a revisit point within max_distance
  double share = 0.0;              ///< with_neighbour / points
  ErrorStats distance;             ///< m, over the points with a neighbour
};

/// Throws std::invalid_argument when a setting is out of range or no scan has a pose.
ConsistencyResult consistency(const std::vector<TimedPoints>& scans, const Trajectory& trajectory,
                              const ConsistencySettings& settings = {});

}  // namespace a1slam::eval

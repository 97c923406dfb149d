// eval/places.hpp — how well place descriptors find where the robot has been before, judged by
// a reference trajectory: keyframes are kept and described as the loop closer does, each is
// asked for the kept keyframes it most resembles among those far enough behind along the path,
// and the answer is right when the reference puts the two close and the descriptor's rotation
// agrees. Recall is measured at a stated precision, as place recognition is usually reported.
#pragma once

#include <cstddef>

#include "a1slam/eval/consistency.hpp"
#include "a1slam/loop_closure.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam::eval {

struct PlaceRecallSettings {
  /// How keyframes are kept and described (loop.keyframe_*, loop.place_*), and how far along
  /// the path a place must be behind a query for it to be found (loop.min_travel).
  LoopSettings loop;
  double revisit_distance = 1.5;    ///< m; a place this close (by the reference) is a revisit
  double max_yaw_error_deg = 15.0;  ///< deg between the descriptor's rotation and the reference's
  std::size_t candidates = 16;      ///< the places a search would verify
  double precision = 0.95;          ///< recall is reported at this precision of the best match
  double max_dt = 0.01;             ///< s, between a scan and the reference pose it takes
};

struct PlaceRecallResult {
  std::size_t places = 0;       ///< kept keyframes described
  std::size_t queries = 0;      ///< of them, with places far enough behind to search
  std::size_t revisits = 0;     ///< of the queries, those with a revisit among the places
  std::size_t best_right = 0;   ///< queries whose best match is a revisit, rotation right
  std::size_t among_right = 0;  ///< queries with such a one among the first `candidates`
  double recall_best = 0.0;     ///< best_right / revisits
  double recall_among = 0.0;    ///< among_right / revisits
  /// The largest share of revisits found by the best match alone when it is taken only below a
  /// descriptor distance chosen so that at least `precision` of those taken are right.
  double recall_at_precision = 0.0;
  double distance_at_precision = 0.0;  ///< that distance bound (0..1)
};

/// Throws std::invalid_argument when a setting is out of range or no scan has a reference pose.
PlaceRecallResult place_recall(const std::vector<TimedPoints>& scans, const Trajectory& reference,
                               const PlaceRecallSettings& settings = {});

}  // namespace a1slam::eval
